// A validating view of one YAML mapping: every read names its key, checks type and range,
// and remembers the key so that finish() can reject the keys nobody asked for (typos).
// Errors are ConfigError with one line: "<file>:<line>: <key.path>: expected <what>, got <what>".
//
// The reader of every softwalk YAML file: scenarios and robots (softwalk_config), the CAN
// bus map (hal/can), the runner's file (tools/robot). Target softwalk_yaml: yaml-cpp only.
#pragma once

#include <yaml-cpp/yaml.h>

#include <array>
#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace softwalk {

/// A configuration error: one line, "<file>:<line>: <key.path>: expected <what>, got <what>".
/// Executables print it and exit with code 2.
/// Control characters in the text (a key or value quoted from the file) are written as \xNN,
/// so that the message stays one printable line whatever the file holds.
class ConfigError : public std::runtime_error {
 public:
  explicit ConfigError(const std::string& what) : std::runtime_error(printable(what)) {}
  static std::string printable(const std::string& text);
};

}  // namespace softwalk

namespace softwalk::config {

class YamlReader {
 public:
  /// Parses a file; a missing file or malformed YAML is a ConfigError. The top level must
  /// be a mapping.
  static YamlReader loadFile(const std::string& path);
  /// The same, then each override "key.path=value" applied to the tree before any read:
  /// the path names nested mapping keys (a missing one is created) and list elements as
  /// key[i]; the value is YAML ("0.2", "[1, 0, 0]", "{at_s: 2}"). Errors in an overridden
  /// value name the override instead of a line of the file.
  static YamlReader loadFile(const std::string& path, const std::vector<std::string>& overrides);

  YamlReader(YAML::Node node, std::string file, std::string key_prefix,
             std::shared_ptr<const std::vector<std::string>> overridden = nullptr);

  bool has(const std::string& key) const;
  /// Whether the key is present and a mapping (for keys that take a scalar or a mapping).
  bool hasMapping(const std::string& key) const;

  double getDouble(const std::string& key, double min, double max);
  double getDouble(const std::string& key, double fallback, double min, double max);
  int getInt(const std::string& key, int fallback, int min, int max);
  bool getBool(const std::string& key, bool fallback);
  std::string getString(const std::string& key);
  std::string getString(const std::string& key, const std::string& fallback);
  /// A string that must be one of `choices`.
  std::string getChoice(const std::string& key, const std::vector<std::string>& choices,
                        const std::string& fallback);
  std::vector<std::string> getStringList(const std::string& key);
  /// A list of mappings (e.g. footsteps); each element reads as a YamlReader whose keys
  /// are reported as key[i].name.
  std::vector<YamlReader> getMappingList(const std::string& key);
  /// A list of exactly 3 numbers, each in [-limit, limit] (a vector: a COM offset, an
  /// impulse); `what` ends the expectation in the message, e.g. "(m, link frame)".
  std::array<double, 3> getVector3(const std::string& key, double limit, const std::string& what = "");
  /// The same, optional: `fallback` when the key is absent.
  std::array<double, 3> getVector3(const std::string& key, const std::array<double, 3>& fallback,
                                   double limit, const std::string& what = "");
  /// The raw elements of a list, for lists of mixed scalars and sequences (poles).
  std::vector<YAML::Node> getList(const std::string& key);
  /// A nested mapping (required or optional: an absent optional one reads as empty).
  YamlReader child(const std::string& key);
  YamlReader optionalChild(const std::string& key);
  /// The keys of this mapping, in file order (for maps keyed by joint name).
  std::vector<std::string> keys() const;

  /// Rejects keys that were never read. Call when all reads are done.
  void finish() const;

  [[noreturn]] void fail(const std::string& key, const std::string& expected,
                         const std::string& got) const;
  const std::string& file() const { return file_; }
  std::string keyPath(const std::string& key) const;

 private:
  YAML::Node at(const std::string& key, bool required);
  /// file:line of a node; "file (--set p)" when the key path lies under an override.
  std::string location(const YAML::Node& node, const std::string& path) const;

  YAML::Node node_;
  std::string file_;
  std::string prefix_;
  mutable std::set<std::string> used_;
  std::shared_ptr<const std::vector<std::string>> overridden_;  // the overrides' key paths
};

/// The directory part of a path ("" -> ".").
std::string directoryOf(const std::string& path);
/// `relative` resolved against `base_dir` unless it is absolute.
std::string resolvePath(const std::string& base_dir, const std::string& relative);
bool fileExists(const std::string& path);

}  // namespace softwalk::config
