#include "softwalk/yaml_reader.hpp"

#include <sys/stat.h>

#include <cmath>
#include <fstream>
#include <sstream>

namespace softwalk {

std::string ConfigError::printable(const std::string& text) {
  static const char* const kHex = "0123456789abcdef";
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    const auto u = static_cast<unsigned char>(c);
    if (u < 0x20 || u == 0x7f) {
      out += "\\x";
      out += kHex[u >> 4];
      out += kHex[u & 0xf];
    } else {
      out += c;
    }
  }
  return out;
}

}  // namespace softwalk

namespace softwalk::config {

namespace {

std::string describe(const YAML::Node& node) {
  if (!node.IsDefined() || node.IsNull()) return "nothing";
  if (node.IsMap()) return "a mapping";
  if (node.IsSequence()) return "a list";
  return "\"" + node.Scalar() + "\"";
}

std::string formatRange(double min, double max) {
  std::ostringstream s;
  s << "[" << min << ", " << max << "]";
  return s.str();
}

}  // namespace

bool fileExists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

std::string directoryOf(const std::string& path) {
  const auto slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

std::string resolvePath(const std::string& base_dir, const std::string& relative) {
  if (!relative.empty() && relative[0] == '/') return relative;
  return base_dir + "/" + relative;
}

YamlReader YamlReader::loadFile(const std::string& path) { return loadFile(path, {}); }

namespace {

// One step of an override's key path: a mapping key, or a list index (key[i]).
struct PathStep {
  std::string key;
  int index = -1;
};

std::vector<PathStep> parsePath(const std::string& path, const std::string& what) {
  std::vector<PathStep> steps;
  size_t i = 0;
  while (i < path.size()) {
    if (path[i] == '[') {
      const size_t close = path.find(']', i);
      if (steps.empty() || close == std::string::npos || close == i + 1)
        throw ConfigError(what + ": expected key.path[index]=value");
      const std::string digits = path.substr(i + 1, close - i - 1);
      if (digits.find_first_not_of("0123456789") != std::string::npos || digits.size() > 6)
        throw ConfigError(what + ": list index \"" + digits + "\" is not a non-negative integer");
      steps.push_back({"", std::stoi(digits)});
      i = close + 1;
      if (i < path.size() && path[i] == '.') ++i;
      continue;
    }
    const size_t end = path.find_first_of(".[", i);
    const std::string key = path.substr(i, end == std::string::npos ? std::string::npos : end - i);
    if (key.empty()) throw ConfigError(what + ": empty key in the path");
    steps.push_back({key, -1});
    if (end == std::string::npos) break;
    i = end + (path[end] == '.' ? 1 : 0);
    if (path[end] == '.' && i == path.size()) throw ConfigError(what + ": empty key in the path");
  }
  if (steps.empty()) throw ConfigError(what + ": expected key.path=value");
  return steps;
}

void applyOverride(YAML::Node root, const std::string& path, const std::string& value,
                   const std::string& what) {
  YAML::Node parsed;
  try {
    parsed = YAML::Load(value);
  } catch (const YAML::Exception& e) {
    throw ConfigError(what + ": malformed YAML value: " + e.msg);
  }
  const std::vector<PathStep> steps = parsePath(path, what);
  // yaml-cpp nodes are handles: walking with reset() keeps a reference into the tree.
  YAML::Node node = root;
  for (size_t k = 0; k < steps.size(); ++k) {
    const PathStep& step = steps[k];
    const bool last = k + 1 == steps.size();
    if (step.index >= 0) {
      if (!node.IsSequence() || step.index >= static_cast<int>(node.size()))
        throw ConfigError(what + ": [" + std::to_string(step.index) + "] is not an element of a list in the file");
      if (last) {
        node[static_cast<size_t>(step.index)] = parsed;
        return;
      }
      YAML::Node next = node[static_cast<size_t>(step.index)];
      node.reset(next);
      continue;
    }
    if (node.IsDefined() && !node.IsNull() && !node.IsMap())
      throw ConfigError(what + ": \"" + step.key + "\" is looked up in something that is not a mapping");
    if (last) {
      node[step.key] = parsed;
      return;
    }
    if (!node[step.key].IsDefined() || node[step.key].IsNull()) node[step.key] = YAML::Node(YAML::NodeType::Map);
    YAML::Node next = node[step.key];
    node.reset(next);
  }
}

// The key path as the reader spells it (list indices included): "walk.footsteps[1].x_m".
std::string canonicalPath(const std::vector<PathStep>& steps) {
  std::string out;
  for (const PathStep& s : steps) {
    if (s.index >= 0) out += "[" + std::to_string(s.index) + "]";
    else out += (out.empty() ? "" : ".") + s.key;
  }
  return out;
}

}  // namespace

YamlReader YamlReader::loadFile(const std::string& path, const std::vector<std::string>& overrides) {
  if (!fileExists(path)) throw ConfigError(path + ": cannot open file (no such file)");
  YAML::Node root;
  try {
    root = YAML::LoadFile(path);
  } catch (const YAML::Exception& e) {
    std::ostringstream s;
    s << path << ":" << e.mark.line + 1 << ": malformed YAML: " << e.msg;
    throw ConfigError(s.str());
  }
  if (!root.IsMap()) {
    throw ConfigError(path + ": expected a YAML mapping at the top level, got " + describe(root));
  }
  auto overridden = std::make_shared<std::vector<std::string>>();
  for (const std::string& o : overrides) {
    const std::string what = path + " (--set " + o + ")";
    const size_t eq = o.find('=');
    if (eq == std::string::npos || eq == 0) throw ConfigError(what + ": expected key.path=value");
    const std::string key_path = o.substr(0, eq);
    applyOverride(root, key_path, o.substr(eq + 1), what);
    overridden->push_back(canonicalPath(parsePath(key_path, what)));
  }
  return YamlReader(root, path, "", overridden->empty() ? nullptr : std::move(overridden));
}

YamlReader::YamlReader(YAML::Node node, std::string file, std::string key_prefix,
                       std::shared_ptr<const std::vector<std::string>> overridden)
    : node_(std::move(node)),
      file_(std::move(file)),
      prefix_(std::move(key_prefix)),
      overridden_(std::move(overridden)) {}

std::string YamlReader::keyPath(const std::string& key) const {
  return prefix_.empty() ? key : prefix_ + "." + key;
}

std::string YamlReader::location(const YAML::Node& node, const std::string& path) const {
  if (overridden_) {
    // A key under an override, or one an override created (an unknown key made by --set).
    auto under = [](const std::string& inner, const std::string& outer) {
      return inner.compare(0, outer.size(), outer) == 0 &&
             (inner.size() == outer.size() || inner[outer.size()] == '.' || inner[outer.size()] == '[');
    };
    for (const std::string& o : *overridden_)
      if (!path.empty() && (under(path, o) || under(o, path))) return file_ + " (--set " + o + ")";
  }
  const YAML::Mark mark = node.Mark();
  if (mark.line < 0) return file_;
  return file_ + ":" + std::to_string(mark.line + 1);
}

void YamlReader::fail(const std::string& key, const std::string& expected,
                      const std::string& got) const {
  const YAML::Node n = node_.IsMap() ? node_[key] : YAML::Node();
  const std::string where = n.IsDefined() ? location(n, keyPath(key)) : location(node_, prefix_);
  throw ConfigError(where + ": " + keyPath(key) + ": expected " + expected + ", got " + got);
}

bool YamlReader::has(const std::string& key) const {
  return node_.IsMap() && node_[key].IsDefined() && !node_[key].IsNull();
}

bool YamlReader::hasMapping(const std::string& key) const { return has(key) && node_[key].IsMap(); }

YAML::Node YamlReader::at(const std::string& key, bool required) {
  used_.insert(key);
  YAML::Node n = node_.IsMap() ? node_[key] : YAML::Node();
  if (required && (!n.IsDefined() || n.IsNull())) {
    throw ConfigError(location(node_, prefix_) + ": " + keyPath(key) + ": missing required key");
  }
  return n;
}

double YamlReader::getDouble(const std::string& key, double min, double max) {
  const YAML::Node n = at(key, true);
  double value = 0.0;
  try {
    if (!n.IsScalar()) throw YAML::Exception(n.Mark(), "not a scalar");
    value = n.as<double>();
  } catch (const YAML::Exception&) {
    fail(key, "a number in " + formatRange(min, max), describe(n));
  }
  if (!std::isfinite(value) || value < min || value > max) {
    fail(key, "a number in " + formatRange(min, max), describe(n));
  }
  return value;
}

double YamlReader::getDouble(const std::string& key, double fallback, double min, double max) {
  if (!has(key)) {
    used_.insert(key);
    return fallback;
  }
  return getDouble(key, min, max);
}

int YamlReader::getInt(const std::string& key, int fallback, int min, int max) {
  if (!has(key)) {
    used_.insert(key);
    return fallback;
  }
  const YAML::Node n = at(key, true);
  long long value = 0;
  try {
    if (!n.IsScalar()) throw YAML::Exception(n.Mark(), "not a scalar");
    value = n.as<long long>();
  } catch (const YAML::Exception&) {
    fail(key, "an integer in " + formatRange(min, max), describe(n));
  }
  if (value < min || value > max) fail(key, "an integer in " + formatRange(min, max), describe(n));
  return static_cast<int>(value);
}

bool YamlReader::getBool(const std::string& key, bool fallback) {
  if (!has(key)) {
    used_.insert(key);
    return fallback;
  }
  const YAML::Node n = at(key, true);
  try {
    if (!n.IsScalar()) throw YAML::Exception(n.Mark(), "not a scalar");
    return n.as<bool>();
  } catch (const YAML::Exception&) {
    fail(key, "true or false", describe(n));
  }
}

std::string YamlReader::getString(const std::string& key) {
  const YAML::Node n = at(key, true);
  if (!n.IsScalar()) fail(key, "a string", describe(n));
  return n.Scalar();
}

std::string YamlReader::getString(const std::string& key, const std::string& fallback) {
  if (!has(key)) {
    used_.insert(key);
    return fallback;
  }
  return getString(key);
}

std::string YamlReader::getChoice(const std::string& key, const std::vector<std::string>& choices,
                                  const std::string& fallback) {
  const std::string value = getString(key, fallback);
  for (const auto& c : choices)
    if (c == value) return value;
  std::string expected = "one of";
  for (size_t i = 0; i < choices.size(); ++i) expected += (i ? ", " : " ") + choices[i];
  fail(key, expected, "\"" + value + "\"");
}

std::vector<std::string> YamlReader::getStringList(const std::string& key) {
  const YAML::Node n = at(key, true);
  if (!n.IsSequence()) fail(key, "a list of strings", describe(n));
  std::vector<std::string> out;
  for (const auto& item : n) {
    if (!item.IsScalar()) fail(key, "a list of strings", "an element that is " + describe(item));
    out.push_back(item.Scalar());
  }
  return out;
}

std::vector<YamlReader> YamlReader::getMappingList(const std::string& key) {
  const YAML::Node n = at(key, true);
  if (!n.IsSequence()) fail(key, "a list of mappings", describe(n));
  std::vector<YamlReader> out;
  for (size_t i = 0; i < n.size(); ++i) {
    const YAML::Node item = n[i];
    const std::string path = keyPath(key) + "[" + std::to_string(i) + "]";
    if (!item.IsMap()) {
      throw ConfigError(location(item, path) + ": " + path + ": expected a mapping, got " + describe(item));
    }
    out.emplace_back(item, file_, path, overridden_);
  }
  return out;
}

std::vector<YAML::Node> YamlReader::getList(const std::string& key) {
  const YAML::Node n = at(key, true);
  if (!n.IsSequence()) fail(key, "a list", describe(n));
  std::vector<YAML::Node> out;
  for (const auto& item : n) out.push_back(item);
  return out;
}

std::array<double, 3> YamlReader::getVector3(const std::string& key, const std::array<double, 3>& fallback,
                                             double limit, const std::string& what) {
  if (!has(key)) {
    used_.insert(key);
    return fallback;
  }
  return getVector3(key, limit, what);
}

std::array<double, 3> YamlReader::getVector3(const std::string& key, double limit, const std::string& what) {
  const std::vector<YAML::Node> nodes = getList(key);
  std::ostringstream expected;
  expected << "a list of 3 numbers in [" << -limit << ", " << limit << "]" << (what.empty() ? "" : " ") << what;
  if (nodes.size() != 3) fail(key, expected.str(), std::to_string(nodes.size()) + " elements");
  std::array<double, 3> v{};
  for (size_t i = 0; i < 3; ++i) {
    double x = std::nan("");
    if (nodes[i].IsScalar()) {
      try {
        x = nodes[i].as<double>();
      } catch (const YAML::Exception&) {
      }
    }
    if (!(std::abs(x) <= limit))
      fail(key, expected.str(), nodes[i].IsScalar() ? "\"" + nodes[i].Scalar() + "\"" : "a non-number");
    v[i] = x;
  }
  return v;
}

YamlReader YamlReader::child(const std::string& key) {
  const YAML::Node n = at(key, true);
  if (!n.IsMap()) fail(key, "a mapping", describe(n));
  return YamlReader(n, file_, keyPath(key), overridden_);
}

YamlReader YamlReader::optionalChild(const std::string& key) {
  if (!has(key)) {
    used_.insert(key);
    return YamlReader(YAML::Node(YAML::NodeType::Map), file_, keyPath(key), overridden_);
  }
  return child(key);
}

std::vector<std::string> YamlReader::keys() const {
  std::vector<std::string> out;
  if (!node_.IsMap()) return out;
  for (const auto& kv : node_) out.push_back(kv.first.Scalar());
  return out;
}

void YamlReader::finish() const {
  if (!node_.IsMap()) return;
  for (const auto& kv : node_) {
    const std::string key = kv.first.Scalar();
    if (used_.count(key)) continue;
    std::string known;
    for (const auto& u : used_) known += (known.empty() ? "" : ", ") + u;
    throw ConfigError(location(kv.first, keyPath(key)) + ": " + keyPath(key) + ": unknown key (expected one of: " +
                      known + ")");
  }
}

}  // namespace softwalk::config
