#pragma once
// Reading JSON configuration files into typed structs, with errors that say FILE, FIELD and REASON.
//
//   const ConfigNode root = LoadConfigFile("configs/demo.json");
//   const ConfigNode server = root.Required<ConfigNode>("server");
//   const int port = server.Optional<int>("port", 18944, InRange(1, 65535));
//   const auto mode = server.Required<std::string>("mode", OneOf({"serial", "tcp"}));
//   server.RejectUnknownKeys();  // every key of "server" must have been asked for
//
// A ConfigNode is a value somewhere in a parsed file; it knows the file and its field path
// ("devices[1].tcp.port") so every error can name both. Nodes are cheap to copy and share the
// parsed document. The node remembers which keys of an object the reading code asked about
// (Required, Optional, Find, Has, Child); RejectUnknownKeys then refuses any other key, and
// suggests the closest asked-for key when one is within edit distance 2 ("did you mean 'port'?").
// A missing required key whose one-edit misspelling is present says so.
//
// Files are strict JSON: no comments, no trailing commas, and a key may appear only once per
// object (a second "port" would otherwise silently win).
//
// Supported T in As/Required/Optional/Find: bool, int, double, std::string, ConfigNode (an object),
// and std::vector of std::string, int, double or ConfigNode. Integers must be written without a
// fraction or exponent; a double accepts any number.

#include <cstddef>
#include <filesystem>
#include <functional>
#include <initializer_list>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace ostnav {

// A configuration that cannot be used. what() is "FILE: FIELD: REASON" ("FILE:LINE:COLUMN: REASON"
// for syntax errors, "FILE: REASON" when the whole file is at fault).
class ConfigError : public std::runtime_error {
 public:
  ConfigError(std::string file, std::string field_path, std::string reason, std::size_t line = 0,
              std::size_t column = 0);

  const std::string& file() const { return file_; }
  // Empty when the error concerns the whole file (syntax, empty file, top level not an object).
  const std::string& field_path() const { return field_path_; }
  const std::string& reason() const { return reason_; }
  // 1-based position of a syntax error (the last character the parser read: the end of the
  // offending token); 0 when the error is not a syntax error.
  std::size_t line() const { return line_; }
  std::size_t column() const { return column_; }

 private:
  std::string file_;
  std::string field_path_;
  std::string reason_;
  std::size_t line_;
  std::size_t column_;
};

// A value check: returns an empty string when the value is acceptable, otherwise the reason.
template <typename T>
using ConfigCheck = std::function<std::string(const T&)>;

ConfigCheck<int> InRange(int low, int high);           // low <= value <= high
ConfigCheck<double> InRange(double low, double high);  // low <= value <= high
ConfigCheck<double> Positive();                        // value > 0
ConfigCheck<int> AtLeast(int low);                     // value >= low
ConfigCheck<std::string> NotEmpty();
ConfigCheck<std::string> OneOf(std::initializer_list<std::string_view> allowed);
ConfigCheck<int> OneOf(std::initializer_list<int> allowed);

namespace config_internal {
struct Document;  // the parsed file and which keys were asked for (config_reader.cc)
}  // namespace config_internal

class ConfigNode {
 public:
  // The file name as it was given to LoadConfigFile (used in messages).
  const std::string& file() const;
  // The folder of the file, absolute; relative paths in the file are relative to it.
  const std::filesystem::path& folder() const;
  // "devices[1].tcp.port"; empty for the top level.
  const std::string& path() const { return path_; }
  std::string ChildPath(std::string_view key) const;

  // This node's value as T; throws ConfigError (expected ..., found ...) on a wrong type.
  template <typename T>
  T As() const;

  // Whether the object has `key` (the key counts as known for RejectUnknownKeys).
  bool Has(std::string_view key) const;
  // The member `key`; throws ConfigError if this is not an object or the key is missing.
  ConfigNode Child(std::string_view key) const;

  template <typename T>
  T Required(std::string_view key, const ConfigCheck<T>& check = {}) const {
    const ConfigNode child = Child(key);
    return child.Checked(child.As<T>(), check);
  }
  // `default_value` when the key is absent; a present value must have the right type and pass.
  template <typename T>
  T Optional(std::string_view key, T default_value, const ConfigCheck<T>& check = {}) const {
    if (!Has(key)) return default_value;
    return Required<T>(key, check);
  }
  // Empty when the key is absent.
  template <typename T>
  std::optional<T> Find(std::string_view key, const ConfigCheck<T>& check = {}) const {
    if (!Has(key)) return std::nullopt;
    return Required<T>(key, check);
  }

  // A path written in the file, made absolute against the file's folder.
  std::filesystem::path ResolvePath(const std::string& written) const;

  // Throws ConfigError if the object has a key that no Has/Child/Required/Optional/Find asked
  // for. Call it after reading every field of an object.
  void RejectUnknownKeys() const;

  // Throws ConfigError naming this node (or its member `key`) with `reason`.
  [[noreturn]] void Fail(const std::string& reason) const;
  [[noreturn]] void FailAt(std::string_view key, const std::string& reason) const;

  // Only LoadConfigFile/ParseConfigText make nodes.
  ConfigNode(std::shared_ptr<config_internal::Document> document, std::size_t value_index,
             std::string path);

 private:
  template <typename T>
  T Checked(T value, const ConfigCheck<T>& check) const {
    if (check) {
      const std::string problem = check(value);
      if (!problem.empty()) Fail(problem);
    }
    return value;
  }
  std::shared_ptr<config_internal::Document> document_;
  std::size_t value_index_;  // which value of the document this node is
  std::string path_;
};

template <>
bool ConfigNode::As<bool>() const;
template <>
int ConfigNode::As<int>() const;
template <>
double ConfigNode::As<double>() const;
template <>
std::string ConfigNode::As<std::string>() const;
template <>
ConfigNode ConfigNode::As<ConfigNode>() const;
template <>
std::vector<std::string> ConfigNode::As<std::vector<std::string>>() const;
template <>
std::vector<int> ConfigNode::As<std::vector<int>>() const;
template <>
std::vector<double> ConfigNode::As<std::vector<double>>() const;
template <>
std::vector<ConfigNode> ConfigNode::As<std::vector<ConfigNode>>() const;

// Reads and parses `file`; the top level must be a JSON object. Throws ConfigError for a file
// that cannot be read, is empty, is not valid JSON (with line and column) or is not an object.
ConfigNode LoadConfigFile(const std::filesystem::path& file);
// The same for text already in memory; `file` names it in messages and relative paths resolve
// against its folder.
ConfigNode ParseConfigText(std::string_view text, const std::filesystem::path& file);

// Edit distance counting insertions, deletions, substitutions and swaps of two neighbouring
// characters (optimal string alignment), used for "did you mean".
std::size_t EditDistance(std::string_view a, std::string_view b);

}  // namespace ostnav
