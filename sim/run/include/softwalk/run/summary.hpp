// The run summary (softwalk-sim --summary FILE): one flat JSON object. Keys are
// added by later features and never renamed (scripts and CI read them).
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace softwalk::run {

/// A number as JSON (%.10g; NaN and infinities as null, which JSON lacks).
std::string jsonNumber(double value);
/// A string as JSON, quoted and escaped.
std::string jsonString(const std::string& s);

class JsonSummary {
 public:
  void set(const std::string& key, const std::string& value);
  void set(const std::string& key, const char* value) { set(key, std::string(value)); }
  void set(const std::string& key, double value);
  void set(const std::string& key, long long value);
  void set(const std::string& key, int value) { set(key, static_cast<long long>(value)); }
  void set(const std::string& key, bool value);
  /// A nested object of numbers, e.g. "sole_model": {"vertical_N_per_m": 3.1e5, ...}.
  void setObject(const std::string& key, const std::vector<std::pair<std::string, double>>& fields);

  /// A list of strings, e.g. "overrides": ["walk.ssp_s=0.7"].
  void setStrings(const std::string& key, const std::vector<std::string>& values);

  /// A nested JSON value written as is (e.g. a list of other summaries' toString()).
  void setJson(const std::string& key, const std::string& json) { setRaw(key, json); }

  std::string toString() const;
  /// Writes to `path` ("-" for stdout). Returns false with `error` set on failure.
  bool write(const std::string& path, std::string& error) const;

 private:
  void setRaw(const std::string& key, std::string json);
  std::vector<std::pair<std::string, std::string>> entries_;  // insertion order
};

}  // namespace softwalk::run
