#include "softwalk/run/summary.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

namespace softwalk::run {

std::string jsonNumber(double value) {
  if (!std::isfinite(value)) return "null";  // JSON has no NaN/inf
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.10g", value);
  return buf;
}

std::string jsonString(const std::string& s) {
  std::string out = "\"";
  for (const char c : s) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof(buf), "\\u%04x", c);
          out += buf;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

void JsonSummary::setRaw(const std::string& key, std::string json) {
  for (auto& [k, v] : entries_) {
    if (k == key) {
      v = std::move(json);
      return;
    }
  }
  entries_.emplace_back(key, std::move(json));
}

void JsonSummary::set(const std::string& key, const std::string& value) { setRaw(key, jsonString(value)); }

void JsonSummary::setStrings(const std::string& key, const std::vector<std::string>& values) {
  std::string json = "[";
  for (size_t i = 0; i < values.size(); ++i) json += (i ? ", " : "") + jsonString(values[i]);
  setRaw(key, json + "]");
}

void JsonSummary::set(const std::string& key, double value) { setRaw(key, jsonNumber(value)); }

void JsonSummary::setObject(const std::string& key,
                            const std::vector<std::pair<std::string, double>>& fields) {
  std::string json = "{";
  for (size_t i = 0; i < fields.size(); ++i)
    json += (i ? ", " : "") + jsonString(fields[i].first) + ": " + jsonNumber(fields[i].second);
  setRaw(key, json + "}");
}

void JsonSummary::set(const std::string& key, long long value) { setRaw(key, std::to_string(value)); }

void JsonSummary::set(const std::string& key, bool value) { setRaw(key, value ? "true" : "false"); }

std::string JsonSummary::toString() const {
  std::ostringstream s;
  s << "{\n";
  for (size_t i = 0; i < entries_.size(); ++i) {
    s << "  " << jsonString(entries_[i].first) << ": " << entries_[i].second
      << (i + 1 < entries_.size() ? ",\n" : "\n");
  }
  s << "}\n";
  return s.str();
}

bool JsonSummary::write(const std::string& path, std::string& error) const {
  if (path == "-") {
    std::cout << toString();
    return true;
  }
  std::ofstream out(path);
  if (!out) {
    error = "cannot write " + path;
    return false;
  }
  out << toString();
  out.close();
  if (!out) {
    error = "cannot write " + path;
    return false;
  }
  return true;
}

}  // namespace softwalk::run
