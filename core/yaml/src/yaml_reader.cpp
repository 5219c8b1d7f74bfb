#include "softwalk/yaml_reader.hpp"

#include <sys/stat.h>

#include <cmath>
#include <fstream>
#include <sstream>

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

YamlReader YamlReader::loadFile(const std::string& path) {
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
  return YamlReader(root, path, "");
}

YamlReader::YamlReader(YAML::Node node, std::string file, std::string key_prefix)
    : node_(std::move(node)), file_(std::move(file)), prefix_(std::move(key_prefix)) {}

std::string YamlReader::keyPath(const std::string& key) const {
  return prefix_.empty() ? key : prefix_ + "." + key;
}

std::string YamlReader::location(const YAML::Node& node) const {
  const YAML::Mark mark = node.Mark();
  if (mark.line < 0) return file_;
  return file_ + ":" + std::to_string(mark.line + 1);
}

void YamlReader::fail(const std::string& key, const std::string& expected,
                      const std::string& got) const {
  const YAML::Node n = node_.IsMap() ? node_[key] : YAML::Node();
  const std::string where = (n.IsDefined() ? location(n) : location(node_));
  throw ConfigError(where + ": " + keyPath(key) + ": expected " + expected + ", got " + got);
}

bool YamlReader::has(const std::string& key) const {
  return node_.IsMap() && node_[key].IsDefined() && !node_[key].IsNull();
}

YAML::Node YamlReader::at(const std::string& key, bool required) {
  used_.insert(key);
  YAML::Node n = node_.IsMap() ? node_[key] : YAML::Node();
  if (required && (!n.IsDefined() || n.IsNull())) {
    throw ConfigError(location(node_) + ": " + keyPath(key) + ": missing required key");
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
      throw ConfigError(location(item) + ": " + path + ": expected a mapping, got " + describe(item));
    }
    out.emplace_back(item, file_, path);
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

YamlReader YamlReader::child(const std::string& key) {
  const YAML::Node n = at(key, true);
  if (!n.IsMap()) fail(key, "a mapping", describe(n));
  return YamlReader(n, file_, keyPath(key));
}

YamlReader YamlReader::optionalChild(const std::string& key) {
  if (!has(key)) {
    used_.insert(key);
    return YamlReader(YAML::Node(YAML::NodeType::Map), file_, keyPath(key));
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
    throw ConfigError(location(kv.first) + ": " + keyPath(key) + ": unknown key (expected one of: " +
                      known + ")");
  }
}

}  // namespace softwalk::config
