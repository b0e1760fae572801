#include "core/config_reader.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cstdint>
#include <limits>
#include <map>
#include <set>
#include <sstream>
#include <utility>

#include "core/atomic_file.h"

namespace ostnav {

using Json = nlohmann::ordered_json;  // keeps the file's key order, so errors come in file order

namespace config_internal {

struct Document {
  std::string file;              // as given, for messages
  std::filesystem::path folder;  // absolute
  Json root;
  // Nodes refer to values by index; the values live in `root` and never move (it is not changed
  // after parsing).
  std::vector<const Json*> values;
  std::map<const Json*, std::size_t> index_of;
  // For each object, the keys the reading code asked about.
  std::map<const Json*, std::set<std::string, std::less<>>> asked;

  std::size_t Register(const Json* value) {
    const auto [it, inserted] = index_of.emplace(value, values.size());
    if (inserted) values.push_back(value);
    return it->second;
  }
};

}  // namespace config_internal

namespace {

using config_internal::Document;

std::string Quoted(std::string_view text) {
  // Appended piece by piece: GCC 12 gives a false -Wrestrict on "'" + std::string(...).
  std::string quoted = "'";
  quoted.append(text).push_back('\'');
  return quoted;
}

// "the string \"8765\"", "the number 8765.5", "an array", ... for "expected X, found Y".
std::string Describe(const Json& value) {
  constexpr std::size_t kMaxShown = 40;
  switch (value.type()) {
    case Json::value_t::null:
      return "null";
    case Json::value_t::boolean:
      return std::string("the boolean ") + (value.get<bool>() ? "true" : "false");
    case Json::value_t::number_integer:
    case Json::value_t::number_unsigned:
    case Json::value_t::number_float:
      return "the number " + value.dump();
    case Json::value_t::string: {
      std::string shown = value.dump();
      if (shown.size() > kMaxShown) shown = shown.substr(0, kMaxShown) + "...\"";
      return "the string " + shown;
    }
    case Json::value_t::array:
      return "an array";
    case Json::value_t::object:
      return "an object";
    default:
      return "a value of an unsupported kind";
  }
}

// Line and column (both 1-based) of the byte at `offset` (0-based) in `text`.
std::pair<std::size_t, std::size_t> LineAndColumn(std::string_view text, std::size_t offset) {
  offset = std::min(offset, text.size());
  const std::string_view before = text.substr(0, offset);
  const std::size_t line =
      1 + static_cast<std::size_t>(std::count(before.begin(), before.end(), '\n'));
  const std::size_t last_newline = before.rfind('\n');
  const std::size_t column =
      last_newline == std::string_view::npos ? offset + 1 : offset - last_newline;
  return {line, column};
}

// nlohmann's message is "[json.exception.parse_error.101] parse error at line L, column C:
// <reason>"; its column counts differently from ours, so keep only the reason.
std::string ParserReason(const std::string& what) {
  const std::size_t at = what.find("column ");
  if (at != std::string::npos) {
    const std::size_t colon = what.find(": ", at);
    if (colon != std::string::npos) return what.substr(colon + 2);
  }
  return what;
}

std::string ElementPath(const std::string& path, std::size_t index) {
  return path + "[" + std::to_string(index) + "]";
}

// The key among `candidates` closest to `key`, if within edit distance 2 (ties: alphabetical).
std::optional<std::string> ClosestKey(std::string_view key,
                                      const std::set<std::string, std::less<>>& candidates) {
  constexpr std::size_t kMaxDistance = 2;
  std::optional<std::string> best;
  std::size_t best_distance = kMaxDistance + 1;
  for (const std::string& candidate : candidates) {
    const std::size_t distance = EditDistance(key, candidate);
    if (distance < best_distance) {
      best = candidate;
      best_distance = distance;
    }
  }
  return best;
}

// Parser callback that refuses a key written twice in one object (nlohmann would keep the last
// one silently). It tracks where the parser is, to name the object in the error.
class DuplicateKeyGuard {
 public:
  explicit DuplicateKeyGuard(std::string file) : file_(std::move(file)) {}

  bool operator()(int /*depth*/, nlohmann::json::parse_event_t event, Json& parsed) {
    using Event = nlohmann::json::parse_event_t;
    switch (event) {
      case Event::object_start:
        BeginElement();
        frames_.emplace_back(/*array=*/false);
        break;
      case Event::array_start:
        BeginElement();
        frames_.emplace_back(/*array=*/true);
        break;
      case Event::object_end:
      case Event::array_end:
        frames_.pop_back();
        break;
      case Event::key: {
        Frame& frame = frames_.back();
        frame.key = parsed.get<std::string>();
        if (!frame.keys.insert(frame.key).second) {
          throw ConfigError(file_, CurrentPath(),
                            "this key appears twice in the same object; keep only one");
        }
        break;
      }
      case Event::value:
        BeginElement();
        break;
    }
    return true;
  }

 private:
  struct Frame {
    explicit Frame(bool array) : is_array(array) {}
    bool is_array;
    std::size_t next_index = 0;  // arrays: the index the next element gets
    std::string key;             // objects: the key being read
    std::set<std::string> keys;  // objects: every key read so far
  };

  void BeginElement() {
    if (!frames_.empty() && frames_.back().is_array) ++frames_.back().next_index;
  }

  std::string CurrentPath() const {
    std::string path;
    for (const Frame& frame : frames_) {
      if (frame.is_array) {
        path = ElementPath(path, frame.next_index - 1);
      } else {
        path += (path.empty() ? "" : ".") + frame.key;
      }
    }
    return path;
  }

  std::string file_;
  std::vector<Frame> frames_;
};

}  // namespace

// ---------------------------------------------------------------------------------------------
// ConfigError

ConfigError::ConfigError(std::string file, std::string field_path, std::string reason,
                         std::size_t line, std::size_t column)
    : std::runtime_error(line > 0 ? file + ":" + std::to_string(line) + ":" +
                                        std::to_string(column) + ": " + reason
                         : field_path.empty() ? file + ": " + reason
                                              : file + ": " + field_path + ": " + reason),
      file_(std::move(file)),
      field_path_(std::move(field_path)),
      reason_(std::move(reason)),
      line_(line),
      column_(column) {}

// ---------------------------------------------------------------------------------------------
// Checks

ConfigCheck<int> InRange(int low, int high) {
  return [low, high](const int& value) -> std::string {
    if (value >= low && value <= high) return "";
    return std::to_string(value) + " is out of range: expected " + std::to_string(low) + " to " +
           std::to_string(high);
  };
}

ConfigCheck<double> InRange(double low, double high) {
  return [low, high](const double& value) -> std::string {
    if (value >= low && value <= high) return "";
    return Json(value).dump() + " is out of range: expected " + Json(low).dump() + " to " +
           Json(high).dump();
  };
}

ConfigCheck<double> Positive() {
  return [](const double& value) -> std::string {
    if (value > 0) return "";
    return Json(value).dump() + " is not allowed: expected a number greater than 0";
  };
}

ConfigCheck<int> AtLeast(int low) {
  return [low](const int& value) -> std::string {
    if (value >= low) return "";
    return std::to_string(value) + " is out of range: expected at least " + std::to_string(low);
  };
}

ConfigCheck<std::string> NotEmpty() {
  return [](const std::string& value) -> std::string {
    return value.empty() ? "must not be empty" : "";
  };
}

ConfigCheck<std::string> OneOf(std::initializer_list<std::string_view> allowed_list) {
  return [allowed = std::vector<std::string>(allowed_list.begin(), allowed_list.end())](
             const std::string& value) -> std::string {
    if (std::find(allowed.begin(), allowed.end(), value) != allowed.end()) return "";
    std::string list;
    for (std::size_t i = 0; i < allowed.size(); ++i) {
      list += (i == 0 ? "" : i + 1 == allowed.size() ? " or " : ", ") + Json(allowed[i]).dump();
    }
    return Json(value).dump() + " is not allowed: expected " + list;
  };
}

ConfigCheck<int> OneOf(std::initializer_list<int> allowed_list) {
  return [allowed = std::vector<int>(allowed_list)](const int& value) -> std::string {
    if (std::find(allowed.begin(), allowed.end(), value) != allowed.end()) return "";
    std::string list;
    for (std::size_t i = 0; i < allowed.size(); ++i) {
      list += (i == 0 ? "" : i + 1 == allowed.size() ? " or " : ", ") + std::to_string(allowed[i]);
    }
    return std::to_string(value) + " is not allowed: expected " + list;
  };
}

// ---------------------------------------------------------------------------------------------
// ConfigNode

ConfigNode::ConfigNode(std::shared_ptr<Document> document, std::size_t value_index,
                       std::string path)
    : document_(std::move(document)), value_index_(value_index), path_(std::move(path)) {}

const std::string& ConfigNode::file() const {
  return document_->file;
}
const std::filesystem::path& ConfigNode::folder() const {
  return document_->folder;
}

std::string ConfigNode::ChildPath(std::string_view key) const {
  return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
}

void ConfigNode::Fail(const std::string& reason) const {
  throw ConfigError(document_->file, path_, reason);
}

void ConfigNode::FailAt(std::string_view key, const std::string& reason) const {
  throw ConfigError(document_->file, ChildPath(key), reason);
}

namespace {
const Json& ValueOf(const Document& document, std::size_t index) {
  return *document.values[index];
}
}  // namespace

template <>
bool ConfigNode::As<bool>() const {
  const Json& value = ValueOf(*document_, value_index_);
  if (!value.is_boolean()) Fail("expected true or false, found " + Describe(value));
  return value.get<bool>();
}

template <>
int ConfigNode::As<int>() const {
  const Json& value = ValueOf(*document_, value_index_);
  if (!value.is_number_integer()) Fail("expected an integer, found " + Describe(value));
  // Compare in the type nlohmann stored, so a huge unsigned value cannot wrap around.
  const bool fits = value.is_number_unsigned()
                        ? value.get<std::uint64_t>() <=
                              static_cast<std::uint64_t>(std::numeric_limits<int>::max())
                        : value.get<std::int64_t>() >= std::numeric_limits<int>::min() &&
                              value.get<std::int64_t>() <= std::numeric_limits<int>::max();
  if (!fits) Fail("the integer " + value.dump() + " is too large");
  return static_cast<int>(value.get<std::int64_t>());
}

template <>
double ConfigNode::As<double>() const {
  const Json& value = ValueOf(*document_, value_index_);
  if (!value.is_number()) Fail("expected a number, found " + Describe(value));
  return value.get<double>();
}

template <>
std::string ConfigNode::As<std::string>() const {
  const Json& value = ValueOf(*document_, value_index_);
  if (!value.is_string()) Fail("expected a string, found " + Describe(value));
  return value.get<std::string>();
}

template <>
ConfigNode ConfigNode::As<ConfigNode>() const {
  const Json& value = ValueOf(*document_, value_index_);
  if (!value.is_object()) Fail("expected an object { ... }, found " + Describe(value));
  return *this;
}

template <>
std::vector<ConfigNode> ConfigNode::As<std::vector<ConfigNode>>() const {
  const Json& value = ValueOf(*document_, value_index_);
  if (!value.is_array()) Fail("expected an array [ ... ], found " + Describe(value));
  std::vector<ConfigNode> elements;
  elements.reserve(value.size());
  for (std::size_t i = 0; i < value.size(); ++i) {
    elements.emplace_back(document_, document_->Register(&value[i]), ElementPath(path_, i));
  }
  return elements;
}

namespace {
template <typename T>
std::vector<T> ElementsAs(const std::vector<ConfigNode>& elements) {
  std::vector<T> values;
  values.reserve(elements.size());
  for (const ConfigNode& element : elements) values.push_back(element.As<T>());
  return values;
}
}  // namespace

template <>
std::vector<std::string> ConfigNode::As<std::vector<std::string>>() const {
  return ElementsAs<std::string>(As<std::vector<ConfigNode>>());
}

template <>
std::vector<int> ConfigNode::As<std::vector<int>>() const {
  return ElementsAs<int>(As<std::vector<ConfigNode>>());
}

template <>
std::vector<double> ConfigNode::As<std::vector<double>>() const {
  return ElementsAs<double>(As<std::vector<ConfigNode>>());
}

bool ConfigNode::Has(std::string_view key) const {
  const Json& value = ValueOf(*document_, value_index_);
  if (!value.is_object()) Fail("expected an object { ... }, found " + Describe(value));
  document_->asked[&value].emplace(key);
  return value.contains(std::string(key));
}

ConfigNode ConfigNode::Child(std::string_view key) const {
  if (!Has(key)) {
    // A misspelt key is the likely cause; say so rather than only "missing".
    const Json& value = ValueOf(*document_, value_index_);
    const auto& asked = document_->asked[&value];
    for (const auto& [present, unused] : value.items()) {
      // One edit only: two would take "port" for a misspelt "host".
      if (!asked.contains(present) && EditDistance(present, key) <= 1) {
        FailAt(key, "required field is missing (the object has " + Quoted(present) +
                        ": a misspelling?)");
      }
    }
    FailAt(key, "required field is missing");
  }
  const Json& child = ValueOf(*document_, value_index_).at(std::string(key));
  return ConfigNode(document_, document_->Register(&child), ChildPath(key));
}

std::filesystem::path ConfigNode::ResolvePath(const std::string& written) const {
  const std::filesystem::path path(written);
  return (path.is_absolute() ? path : document_->folder / path).lexically_normal();
}

void ConfigNode::RejectUnknownKeys() const {
  const Json& value = ValueOf(*document_, value_index_);
  if (!value.is_object()) return;
  const auto& asked = document_->asked[&value];
  for (const auto& [key, unused] : value.items()) {
    if (asked.contains(key)) continue;
    const std::optional<std::string> suggestion = ClosestKey(key, asked);
    FailAt(key,
           suggestion ? "unknown key; did you mean " + Quoted(*suggestion) + "?" : "unknown key");
  }
}

// ---------------------------------------------------------------------------------------------
// Loading

ConfigNode ParseConfigText(std::string_view text, const std::filesystem::path& file) {
  auto document = std::make_shared<Document>();
  document->file = file.string();
  document->folder = std::filesystem::absolute(file).parent_path().lexically_normal();

  if (text.find_first_not_of(" \t\r\n") == std::string_view::npos) {
    throw ConfigError(document->file, "", "the file is empty; expected a JSON object { ... }");
  }
  try {
    document->root = Json::parse(text.begin(), text.end(), DuplicateKeyGuard(document->file));
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte is 1-based and points at the character the parser stopped on.
    const auto [line, column] = LineAndColumn(text, e.byte > 0 ? e.byte - 1 : 0);
    throw ConfigError(document->file, "", ParserReason(e.what()), line, column);
  }
  if (!document->root.is_object()) {
    throw ConfigError(
        document->file, "",
        "the top level must be a JSON object { ... }, found " + Describe(document->root));
  }
  const std::size_t root_index = document->Register(&document->root);
  return ConfigNode(document, root_index, "");
}

ConfigNode LoadConfigFile(const std::filesystem::path& file) {
  std::error_code error;
  if (!std::filesystem::exists(file, error)) {
    throw ConfigError(file.string(), "", "the file does not exist");
  }
  if (std::filesystem::is_directory(file, error)) {
    throw ConfigError(file.string(), "", "this is a folder, not a file");
  }
  std::string text;
  try {
    text = ReadFile(file);
  } catch (const std::runtime_error& e) {
    throw ConfigError(file.string(), "", std::string("cannot be read: ") + e.what());
  }
  return ParseConfigText(text, file);
}

std::size_t EditDistance(std::string_view a, std::string_view b) {
  // The dynamic-programming table d[i][j] = distance between a[0, i) and b[0, j), with the
  // transposition of two neighbours counted as one edit ("prot" -> "port").
  std::vector<std::vector<std::size_t>> d(a.size() + 1, std::vector<std::size_t>(b.size() + 1));
  for (std::size_t i = 0; i <= a.size(); ++i) d[i][0] = i;
  for (std::size_t j = 0; j <= b.size(); ++j) d[0][j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t substitution = d[i - 1][j - 1] + (a[i - 1] == b[j - 1] ? 0 : 1);
      d[i][j] = std::min({d[i - 1][j] + 1, d[i][j - 1] + 1, substitution});
      if (i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1]) {
        d[i][j] = std::min(d[i][j], d[i - 2][j - 2] + 1);
      }
    }
  }
  return d[a.size()][b.size()];
}

}  // namespace ostnav
