#include "core/sequence_file.h"

#include "core/atomic_file.h"
#include "core/logging.h"

#include <fcntl.h>
#include <unistd.h>
#include <zlib.h>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <unordered_map>
#include <unordered_set>

namespace ostnav {
namespace {

constexpr std::string_view kFramePrefix = "Seq_Frame";
constexpr std::string_view kTransformSuffix = "Transform";
constexpr std::string_view kStatusSuffix = "TransformStatus";
constexpr std::string_view kKinds = "domain domain list";
// IGSIO pads DimSize and CompressedDataSize with this many spaces so that a recorder can rewrite
// them in place as the file grows (every sample file shows exactly 14).
constexpr std::string_view kValuePadding = "              ";
// Deflate cannot compress by more than about 1032:1, so a CompressedDataSize bounds the size of
// the pixel block a header may honestly claim.
constexpr std::uint64_t kMaxDeflateRatio = 1032;

// ---------------------------------------------------------------------------------------------
// Small text helpers.

bool EndsWith(std::string_view text, std::string_view suffix) {
  return text.size() >= suffix.size() && text.substr(text.size() - suffix.size()) == suffix;
}

bool IsBlank(char c) {
  return c == ' ' || c == '\t' || c == '\r';
}

std::string_view Trim(std::string_view text) {
  while (!text.empty() && IsBlank(text.front())) text.remove_prefix(1);
  while (!text.empty() && IsBlank(text.back())) text.remove_suffix(1);
  return text;
}

bool IsKeyCharacter(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_';
}

bool IsValidKey(std::string_view key) {
  return !key.empty() && std::all_of(key.begin(), key.end(), IsKeyCharacter);
}

// Text values may hold anything printable (and UTF-8), but no control characters: a line with
// those is binary garbage, not a header line.
bool IsValidValue(std::string_view value) {
  return std::none_of(value.begin(), value.end(), [](char c) {
    const auto u = static_cast<unsigned char>(c);
    return (u < 0x20 && c != '\t') || u == 0x7f;
  });
}

bool EqualsIgnoringCase(std::string_view a, std::string_view b) {
  return a.size() == b.size() && std::equal(a.begin(), a.end(), b.begin(), [](char x, char y) {
           return std::tolower(static_cast<unsigned char>(x)) ==
                  std::tolower(static_cast<unsigned char>(y));
         });
}

std::optional<double> ParseDouble(std::string_view text) {
  double value = 0;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || result.ec != std::errc() || result.ptr != text.data() + text.size()) {
    return std::nullopt;
  }
  return value;
}

template <typename Integer>
std::optional<Integer> ParseInteger(std::string_view text) {
  Integer value = 0;
  const auto result = std::from_chars(text.data(), text.data() + text.size(), value);
  if (text.empty() || result.ec != std::errc() || result.ptr != text.data() + text.size()) {
    return std::nullopt;
  }
  return value;
}

// Shortest round-trip form; unlike FormatShortest it keeps the sign of -0, so that a rewritten
// file holds bit-identical doubles.
std::string FormatNumber(double value) {
  if (value == 0.0 && std::signbit(value)) return "-0";
  return FormatShortest(value);
}

std::string FormatMatrix(const Eigen::Matrix4d& m) {
  std::string out;
  const RowMajor16 values = RowMajorFromMatrix(m);
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (i > 0) out += ' ';
    out += FormatNumber(values[i]);
  }
  return out;
}

std::string FrameKeyPrefix(std::size_t frame_index) {
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "Seq_Frame%04zu_", frame_index);
  return buffer;
}

// What a per-frame field name means. Reader and writer share this, so that whatever the writer
// emits reads back as the same kind of field.
enum class FrameFieldKind {
  kTimestamp,
  kUnfilteredTimestamp,
  kFrameNumber,
  kTransform,
  kStatus,
  kText
};

FrameFieldKind ClassifyFrameField(std::string_view name) {
  if (name == "Timestamp") return FrameFieldKind::kTimestamp;
  if (name == "UnfilteredTimestamp") return FrameFieldKind::kUnfilteredTimestamp;
  if (name == "FrameNumber") return FrameFieldKind::kFrameNumber;
  if (name.size() > kStatusSuffix.size() && EndsWith(name, kStatusSuffix)) {
    return FrameFieldKind::kStatus;
  }
  if (name.size() > kTransformSuffix.size() && EndsWith(name, kTransformSuffix)) {
    return FrameFieldKind::kTransform;
  }
  return FrameFieldKind::kText;
}

// Header keys the reader interprets (and the writer writes itself).
bool IsInterpretedHeaderKey(std::string_view key) {
  static const std::unordered_set<std::string_view> keys = {
      "ObjectType",         "NDims",   "BinaryData", "BinaryDataByteOrderMSB",  "CompressedData",
      "CompressedDataSize", "DimSize", "Kinds",      "ElementNumberOfChannels", "ElementType",
      "ElementDataFile"};
  return keys.count(key) > 0;
}

// a * b, or nullopt on overflow.
std::optional<std::uint64_t> CheckedMultiply(std::uint64_t a, std::uint64_t b) {
  std::uint64_t product = 0;
  if (__builtin_mul_overflow(a, b, &product)) return std::nullopt;
  return product;
}

// Bytes in the pixel block: width * height * frames * channels * element size.
std::optional<std::uint64_t> PixelBlockSize(const SequencePixels& pixels, std::uint64_t frames) {
  const std::optional<std::uint64_t> element_size = MetaElementSize(pixels.element_type);
  if (!element_size) return std::nullopt;
  std::optional<std::uint64_t> size = 1;
  for (std::uint64_t factor :
       {pixels.width, pixels.height, frames, pixels.channels, *element_size}) {
    if (size) size = CheckedMultiply(*size, factor);
  }
  return size;
}

// ---------------------------------------------------------------------------------------------
// Reading.

// One frame as its fields are collected; fields may come in any order (PLUS's old layout writes
// a status before its transform).
struct FrameUnderConstruction {
  std::size_t first_line = 0;
  SequenceFrame frame;
  bool has_timestamp = false;
  // Views into the file's bytes, which outlive the parse. A frame has a handful of fields, so
  // linear searches beat hashing here.
  struct Named {
    std::string_view name;
    std::size_t line = 0;
  };
  std::vector<Named> keys;             // every field of this frame, to find repeats
  std::vector<Named> transform_lines;  // parallel to frame.transforms
  struct Status {
    std::string_view name;  // of the transform
    PoseStatus status;
    std::size_t line;
  };
  std::vector<Status> statuses;

  // The entry of `entries` named `name`, or entries.end().
  template <typename Entries>
  static auto Find(Entries& entries, std::string_view name) {
    return std::find_if(entries.begin(), entries.end(),
                        [&](const auto& entry) { return entry.name == name; });
  }
};

class SequenceParser {
 public:
  SequenceParser(std::string_view bytes, std::string_view source_name)
      : bytes_(bytes), source_(source_name) {}

  Sequence Parse() {
    ReadHeaderLines();
    InterpretHeader();
    AssembleFrames();
    ReadPixels();
    WarnAboutMissingStatuses();
    return std::move(sequence_);
  }

 private:
  struct HeaderValue {
    std::string value;
    std::size_t line = 0;
  };

  [[noreturn]] void Fail(std::size_t line, const std::string& problem) const {
    throw SequenceFileError(std::string(source_) + ":" + std::to_string(line) + ": " + problem);
  }

  // Splits the text header into lines up to and including `ElementDataFile = ...`.
  void ReadHeaderLines() {
    std::size_t pos = 0;
    std::size_t line_number = 0;
    while (true) {
      ++line_number;
      if (pos >= bytes_.size()) {
        Fail(line_number, "file ends without an 'ElementDataFile = LOCAL' line (truncated?)");
      }
      const std::size_t end = bytes_.find('\n', pos);
      if (end == std::string_view::npos) {
        Fail(line_number,
             "file ends in the middle of a header line, before 'ElementDataFile = LOCAL' "
             "(truncated?)");
      }
      std::string_view line = bytes_.substr(pos, end - pos);
      pos = end + 1;
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);  // CRLF line ends
      if (!IsValidValue(line)) {
        Fail(line_number,
             "binary data or control characters in the header: garbled line, or the "
             "'ElementDataFile = LOCAL' line is missing");
      }
      const std::size_t equals = line.find('=');
      if (equals == std::string_view::npos) {
        Fail(line_number, "not a 'Key = Value' line: '" + Printable(line) + "'");
      }
      const std::string_view key = Trim(line.substr(0, equals));
      const std::string_view value = Trim(line.substr(equals + 1));
      if (!IsValidKey(key)) Fail(line_number, "invalid key '" + Printable(key) + "'");
      const bool frame_field = key.substr(0, kFramePrefix.size()) == kFramePrefix;
      if (!frame_field) {  // frame fields are checked for repeats within their frame
        if (const auto [it, inserted] = header_keys_.emplace(key, line_number); !inserted) {
          Fail(line_number, std::string(key) + " appears twice (first on line " +
                                std::to_string(it->second) + ")");
        }
      }
      if (key == "ElementDataFile") {
        data_file_ = {std::string(value), line_number};
        data_start_ = pos;
        return;
      }
      if (frame_field) {
        ReadFrameField(key, value, line_number);
      } else if (IsInterpretedHeaderKey(key)) {
        interpreted_[std::string(key)] = {std::string(value), line_number};
      } else {
        sequence_.header_fields.push_back({std::string(key), std::string(value)});
      }
    }
  }

  // A short, printable excerpt of a bad line for the message.
  static std::string Printable(std::string_view text) {
    std::string out;
    for (char c : text.substr(0, 60)) {
      const auto u = static_cast<unsigned char>(c);
      out += (u < 0x20 || u >= 0x7f) ? '?' : c;
    }
    if (text.size() > 60) out += "...";
    return out;
  }

  // `Seq_Frame<index>_<Name> = value`.
  void ReadFrameField(std::string_view key, std::string_view value, std::size_t line) {
    const std::string_view rest = key.substr(kFramePrefix.size());
    const std::size_t underscore = rest.find('_');
    const std::string_view digits = rest.substr(0, underscore);
    if (underscore == std::string_view::npos || digits.empty() || digits.size() > 9 ||
        underscore + 1 >= rest.size() ||
        !std::all_of(digits.begin(), digits.end(), [](char c) { return c >= '0' && c <= '9'; })) {
      Fail(line, std::string(key) + ": not a frame field name (expected Seq_Frame<index>_<Name>)");
    }
    const std::size_t index = *ParseInteger<std::size_t>(digits);
    const std::string_view name = rest.substr(underscore + 1);

    if (current_ == nullptr || current_index_ != index) {
      auto [it, inserted] = frames_.try_emplace(index);
      if (inserted) it->second.first_line = line;
      current_ = &it->second;
      current_index_ = index;
    }
    FrameUnderConstruction& f = *current_;
    if (const auto repeated = f.Find(f.keys, name); repeated != f.keys.end()) {
      Fail(line, std::string(key) + " appears twice (first on line " +
                     std::to_string(repeated->line) + ")");
    }
    f.keys.push_back({name, line});

    switch (ClassifyFrameField(name)) {
      case FrameFieldKind::kTimestamp:
        f.frame.timestamp_s = NumberOrFail(key, value, line);
        f.has_timestamp = true;
        break;
      case FrameFieldKind::kUnfilteredTimestamp:
        f.frame.unfiltered_timestamp_s = NumberOrFail(key, value, line);
        break;
      case FrameFieldKind::kFrameNumber: {
        const auto number = ParseInteger<std::int64_t>(value);
        if (!number)
          Fail(line, std::string(key) + ": '" + Printable(value) + "' is not an integer");
        f.frame.frame_number = *number;
        break;
      }
      case FrameFieldKind::kTransform: {
        SequenceTransform transform;
        transform.name = std::string(name.substr(0, name.size() - kTransformSuffix.size()));
        try {
          transform.matrix = ParseRowMajor(value);
        } catch (const GeometryError& e) {
          Fail(line, std::string(key) + ": " + e.what());
        }
        f.transform_lines.push_back({name.substr(0, transform.name.size()), line});
        f.frame.transforms.push_back(std::move(transform));
        break;
      }
      case FrameFieldKind::kStatus: {
        const std::optional<PoseStatus> status = PoseStatusFromString(value);
        if (!status) {
          Fail(line, std::string(key) + ": unknown status '" + Printable(value) +
                         "' (expected OK, MISSING, OUT_OF_VIEW, OUT_OF_VOLUME, INVALID, ...)");
        }
        f.statuses.push_back({name.substr(0, name.size() - kStatusSuffix.size()), *status, line});
        break;
      }
      case FrameFieldKind::kText:
        f.frame.fields.push_back({std::string(name), std::string(value)});
        break;
    }
  }

  double NumberOrFail(std::string_view key, std::string_view value, std::size_t line) const {
    const std::optional<double> number = ParseDouble(value);
    if (!number) Fail(line, std::string(key) + ": '" + Printable(value) + "' is not a number");
    return *number;
  }

  const HeaderValue& Required(const std::string& key) const {
    const auto it = interpreted_.find(key);
    if (it == interpreted_.end()) Fail(data_file_.line, "the header has no " + key + " line");
    return it->second;
  }

  const HeaderValue* Optional(const std::string& key) const {
    const auto it = interpreted_.find(key);
    return it == interpreted_.end() ? nullptr : &it->second;
  }

  bool BoolOrFail(const HeaderValue& field, const std::string& key) const {
    if (EqualsIgnoringCase(field.value, "True")) return true;
    if (EqualsIgnoringCase(field.value, "False")) return false;
    Fail(field.line, key + ": expected True or False, found '" + Printable(field.value) + "'");
  }

  std::uint64_t CountOrFail(std::string_view text, std::size_t line, const std::string& key) const {
    const auto value = ParseInteger<std::uint64_t>(text);
    if (!value) {
      Fail(line, key + ": '" + Printable(text) + "' is not a non-negative integer");
    }
    return *value;
  }

  void InterpretHeader() {
    if (data_file_.value != "LOCAL") {
      Fail(data_file_.line, "ElementDataFile = " + Printable(data_file_.value) +
                                ": only LOCAL (pixel data in this file) is supported");
    }
    if (const HeaderValue& type = Required("ObjectType"); type.value != "Image") {
      Fail(type.line, "ObjectType = " + Printable(type.value) + ": expected Image");
    }
    if (const HeaderValue& dims = Required("NDims"); dims.value != "3") {
      Fail(dims.line, "NDims = " + Printable(dims.value) +
                          ": only 3 (image width, height, frames) is supported");
    }
    if (const HeaderValue& binary = Required("BinaryData"); !BoolOrFail(binary, "BinaryData")) {
      Fail(binary.line, "BinaryData = False: text pixel data is not supported");
    }
    SequencePixels& pixels = sequence_.pixels;
    if (const HeaderValue* msb = Optional("BinaryDataByteOrderMSB")) {
      pixels.byte_order_msb = BoolOrFail(*msb, "BinaryDataByteOrderMSB");
    }
    if (const HeaderValue* compressed = Optional("CompressedData")) {
      compressed_ = BoolOrFail(*compressed, "CompressedData");
    }
    if (const HeaderValue* size = Optional("CompressedDataSize")) {
      if (!compressed_) {
        Fail(size->line, "CompressedDataSize given but the data is not compressed");
      }
      compressed_size_ = CountOrFail(size->value, size->line, "CompressedDataSize");
      compressed_size_line_ = size->line;
    } else if (compressed_) {
      Fail(Required("CompressedData").line, "CompressedData = True but no CompressedDataSize");
    }
    if (const HeaderValue* kinds = Optional("Kinds"); kinds && kinds->value != kKinds) {
      Fail(kinds->line, "Kinds = " + Printable(kinds->value) + ": expected '" +
                            std::string(kKinds) + "' (the last axis is time)");
    }
    if (const HeaderValue* channels = Optional("ElementNumberOfChannels")) {
      pixels.channels = CountOrFail(channels->value, channels->line, "ElementNumberOfChannels");
    }
    const HeaderValue& type = Required("ElementType");
    if (!MetaElementSize(type.value)) {
      Fail(type.line, "ElementType = " + Printable(type.value) + ": unknown element type");
    }
    pixels.element_type = type.value;

    const HeaderValue& dim_size = Required("DimSize");
    dim_size_line_ = dim_size.line;
    std::vector<std::uint64_t> sizes;
    std::size_t pos = 0;
    const std::string_view text = dim_size.value;
    while (pos < text.size() && sizes.size() <= 3) {
      const std::size_t end = std::min(text.find_first_of(" \t", pos), text.size());
      if (end > pos)
        sizes.push_back(CountOrFail(text.substr(pos, end - pos), dim_size.line, "DimSize"));
      pos = end + 1;
    }
    if (sizes.size() != 3) {
      Fail(dim_size.line,
           "DimSize = " + Printable(text) + ": expected 3 sizes (width height frames)");
    }
    pixels.width = sizes[0];
    pixels.height = sizes[1];
    dim_size_frames_ = sizes[2];
  }

  void AssembleFrames() {
    if (dim_size_frames_ != frames_.size()) {
      Fail(dim_size_line_, "DimSize gives " + std::to_string(dim_size_frames_) +
                               " frames, but the header holds fields for " +
                               std::to_string(frames_.size()) + " frames");
    }
    sequence_.frames.reserve(frames_.size());
    std::size_t expected = 0;
    for (auto& [index, f] : frames_) {
      if (index != expected) {
        Fail(f.first_line, "frame " + std::to_string(index) + " found but frame " +
                               std::to_string(expected) + " is missing");
      }
      ++expected;
      if (!f.has_timestamp) {
        Fail(f.first_line,
             "frame " + std::to_string(index) + " has no " + FrameKeyPrefix(index) + "Timestamp");
      }
      for (const auto& status : f.statuses) {
        if (f.Find(f.transform_lines, status.name) == f.transform_lines.end()) {
          const std::string name(status.name);
          Fail(status.line, FrameKeyPrefix(index) + name + std::string(kStatusSuffix) +
                                ": a status without its transform " + FrameKeyPrefix(index) + name +
                                std::string(kTransformSuffix));
        }
      }
      for (std::size_t t = 0; t < f.frame.transforms.size(); ++t) {
        SequenceTransform& transform = f.frame.transforms[t];
        const auto status = f.Find(f.statuses, transform.name);
        if (status != f.statuses.end()) {
          transform.status = status->status;
        } else {
          // Unknown validity: INVALID, never OK (see the header).
          transform.status = PoseStatus::kInvalid;
          auto& missing = missing_status_[transform.name];
          if (missing.count++ == 0) missing.first_line = f.transform_lines[t].line;
        }
      }
      sequence_.frames.push_back(std::move(f.frame));
    }
    frames_.clear();
    current_ = nullptr;
  }

  void ReadPixels() {
    SequencePixels& pixels = sequence_.pixels;
    const std::optional<std::uint64_t> expected = PixelBlockSize(pixels, sequence_.frames.size());
    if (!expected) Fail(dim_size_line_, "DimSize and ElementType give an impossibly large image");
    const std::string_view data = bytes_.substr(data_start_);
    const std::size_t line = data_file_.line;

    if (!compressed_) {
      if (data.size() < *expected) {
        Fail(line, "truncated pixel data: DimSize and ElementType give " +
                       std::to_string(*expected) + " bytes after ElementDataFile, found " +
                       std::to_string(data.size()));
      }
      if (data.size() > *expected) {
        Fail(line, std::to_string(data.size() - *expected) +
                       " unexpected bytes after the pixel data (DimSize and ElementType give " +
                       std::to_string(*expected) + " bytes)");
      }
      pixels.bytes.assign(data.begin(), data.end());
      return;
    }

    if (data.size() < compressed_size_) {
      Fail(line, "truncated compressed pixel data: CompressedDataSize is " +
                     std::to_string(compressed_size_) + " bytes, found " +
                     std::to_string(data.size()));
    }
    if (data.size() > compressed_size_) {
      Fail(line, std::to_string(data.size() - compressed_size_) +
                     " unexpected bytes after the compressed pixel data (CompressedDataSize " +
                     std::to_string(compressed_size_) + ")");
    }
    // Refuse before allocating: no honest zlib stream of this size inflates to more.
    if (*expected > compressed_size_ * kMaxDeflateRatio + 1024) {
      Fail(compressed_size_line_, "CompressedDataSize " + std::to_string(compressed_size_) +
                                      " cannot hold the " + std::to_string(*expected) +
                                      " bytes that DimSize and ElementType give");
    }
    pixels.bytes.resize(*expected);
    Inflate(data, pixels.bytes, line);
  }

  // Inflates one zlib stream that must fill `out` exactly and use all of `in`.
  void Inflate(std::string_view in, std::vector<std::uint8_t>& out, std::size_t line) const {
    constexpr std::size_t kChunk = 1u << 30;  // zlib counts in 32-bit chunks
    z_stream zs{};
    if (inflateInit(&zs) != Z_OK) Fail(line, "cannot start zlib");
    std::size_t in_fed = 0;
    std::size_t out_fed = 0;
    unsigned char spare = 0;  // receives a byte beyond the expected size, if the stream has one
    int result = Z_OK;
    std::string problem;
    while (true) {
      if (zs.avail_in == 0 && in_fed < in.size()) {
        const std::size_t n = std::min(in.size() - in_fed, kChunk);
        zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(in.data() + in_fed));
        zs.avail_in = static_cast<uInt>(n);
        in_fed += n;
      }
      if (zs.avail_out == 0) {
        const std::size_t n = std::min(out.size() - out_fed, kChunk);
        if (n > 0) {
          zs.next_out = out.data() + out_fed;
          zs.avail_out = static_cast<uInt>(n);
          out_fed += n;
        } else {
          zs.next_out = &spare;
          zs.avail_out = 1;
        }
      }
      result = inflate(&zs, Z_NO_FLUSH);
      if (result == Z_STREAM_END) break;
      if (zs.total_out > out.size()) break;  // wrote into `spare`
      if (result == Z_OK) continue;
      if (result == Z_BUF_ERROR) {
        problem = "compressed pixel data ends before its zlib stream does (truncated or corrupt)";
      } else {
        problem = std::string("corrupt compressed pixel data: ") +
                  (zs.msg != nullptr ? zs.msg : "zlib error " + std::to_string(result));
      }
      break;
    }
    const std::uint64_t total_out = zs.total_out;
    const std::size_t unused_in = zs.avail_in + (in.size() - in_fed);
    inflateEnd(&zs);
    if (!problem.empty()) Fail(line, problem);
    if (total_out != out.size()) {
      Fail(line, "compressed pixel data inflates to " +
                     std::string(total_out > out.size() ? "more than " : "") +
                     std::to_string(total_out) + " bytes; DimSize and ElementType give " +
                     std::to_string(out.size()));
    }
    if (unused_in > 0) {
      Fail(line,
           std::to_string(unused_in) + " bytes follow the zlib stream within CompressedDataSize");
    }
  }

  void WarnAboutMissingStatuses() const {
    for (const auto& [name, missing] : missing_status_) {
      OSTNAV_LOG_WARNING(source_ << ":" << missing.first_line << ": " << name << kTransformSuffix
                                 << " has no " << name << kStatusSuffix << " field in "
                                 << missing.count << " frames; read as INVALID");
    }
  }

  std::string_view bytes_;
  std::string_view source_;
  Sequence sequence_;

  std::unordered_map<std::string, std::size_t> header_keys_;  // key -> line, to find repeats
  std::unordered_map<std::string, HeaderValue> interpreted_;
  HeaderValue data_file_;
  std::size_t data_start_ = 0;

  std::map<std::size_t, FrameUnderConstruction> frames_;  // ordered, sparse while reading
  FrameUnderConstruction* current_ = nullptr;             // the frame of the previous line
  std::size_t current_index_ = 0;

  bool compressed_ = false;
  std::uint64_t compressed_size_ = 0;
  std::size_t compressed_size_line_ = 0;
  std::size_t dim_size_line_ = 0;
  std::uint64_t dim_size_frames_ = 0;

  struct MissingStatus {
    std::size_t count = 0;
    std::size_t first_line = 0;
  };
  std::map<std::string, MissingStatus> missing_status_;  // transform name -> where
};

// ---------------------------------------------------------------------------------------------
// Writing.

[[noreturn]] void FailWrite(const std::string& problem) {
  throw SequenceFileError("cannot write sequence: " + problem);
}

// A value must read back exactly: no line breaks or control characters, no surrounding blanks
// (the reader trims them).
void CheckValue(std::string_view key, std::string_view value) {
  if (!IsValidValue(value) || Trim(value) != value) {
    FailWrite(std::string(key) + ": value has control characters or surrounding blanks");
  }
}

void AppendLine(std::string& out, std::string_view key, std::string_view value) {
  out.append(key).append(" = ").append(value).append("\n");
}

void CheckGeometry(const SequencePixels& pixels) {
  if (!MetaElementSize(pixels.element_type)) {
    FailWrite("unknown element type '" + pixels.element_type + "'");
  }
}

std::vector<std::uint8_t> Deflate(const std::vector<std::uint8_t>& bytes) {
  uLongf size = compressBound(static_cast<uLong>(bytes.size()));
  std::vector<std::uint8_t> out(size);
  if (compress2(out.data(), &size, bytes.data(), static_cast<uLong>(bytes.size()),
                Z_DEFAULT_COMPRESSION) != Z_OK) {
    FailWrite("zlib cannot compress the pixel data");
  }
  out.resize(size);
  return out;
}

// One frame's `Seq_Frame<index>_<Name> = value` lines, appended to `out`.
void AppendFrameFields(std::string& out, const SequenceFrame& frame, std::size_t frame_index) {
  const std::string prefix = FrameKeyPrefix(frame_index);
  auto line = [&](std::string_view name, std::string_view value) {
    out.append(prefix).append(name).append(" = ").append(value).append("\n");
  };
  line("Timestamp", FormatNumber(frame.timestamp_s));
  if (frame.unfiltered_timestamp_s) {
    line("UnfilteredTimestamp", FormatNumber(*frame.unfiltered_timestamp_s));
  }
  if (frame.frame_number) line("FrameNumber", std::to_string(*frame.frame_number));
  for (const SequenceTransform& t : frame.transforms) {
    const std::string field = t.name + std::string(kTransformSuffix);
    if (!IsValidKey(t.name) || ClassifyFrameField(field) != FrameFieldKind::kTransform ||
        &t != frame.FindTransform(t.name)) {
      FailWrite(prefix + field + ": invalid or repeated transform name");
    }
    line(field, FormatMatrix(t.matrix));
    line(t.name + std::string(kStatusSuffix), ToString(t.status));
  }
  for (const SequenceField& field : frame.fields) {
    if (!IsValidKey(field.name) || ClassifyFrameField(field.name) != FrameFieldKind::kText) {
      FailWrite(prefix + field.name + ": this name would not read back as a text field");
    }
    CheckValue(prefix + field.name, field.value);
    line(field.name, field.value);
  }
}

// How the counts that grow with a recording (DimSize's frame count, CompressedDataSize) are
// written: as IGSIO writes a finished file (the value, then 14 spaces), or in a field of fixed
// width that any count fits, so that an appending writer can rewrite them in place.
enum class CountPadding { kIgsio, kFixedWidth };
constexpr std::size_t kFixedCountWidth = 20;  // the digits of the largest std::uint64_t

std::string CountValue(std::uint64_t count, CountPadding padding) {
  std::string value = std::to_string(count);
  if (padding == CountPadding::kIgsio) return value.append(kValuePadding);
  value.resize(kFixedCountWidth, ' ');
  return value;
}

// Throws SequenceFileError if `pixel_bytes` do not fit the geometry of `frame_count` frames.
void CheckPixelBytes(const SequencePixels& pixels, std::size_t frame_count,
                     const std::vector<std::uint8_t>& pixel_bytes) {
  CheckGeometry(pixels);
  const std::optional<std::uint64_t> expected = PixelBlockSize(pixels, frame_count);
  if (!expected || *expected != pixel_bytes.size()) {
    FailWrite("the pixel block holds " + std::to_string(pixel_bytes.size()) + " bytes, but " +
              std::to_string(pixels.width) + " x " + std::to_string(pixels.height) + " x " +
              std::to_string(frame_count) + " frames x " + std::to_string(pixels.channels) +
              " channels of " + pixels.element_type + " need " +
              (expected ? std::to_string(*expected) : std::string("too many")));
  }
}

// The pixel block of `frame_count` frames as the file holds it (zlib-compressed if asked).
// Throws SequenceFileError if the bytes do not fit the geometry.
std::vector<std::uint8_t> PixelBlock(const SequencePixels& pixels, std::size_t frame_count,
                                     const std::vector<std::uint8_t>& pixel_bytes,
                                     const SequenceWriteOptions& options) {
  CheckPixelBytes(pixels, frame_count, pixel_bytes);
  return options.compress ? Deflate(pixel_bytes) : pixel_bytes;
}

// Where the counts stand in a header, for rewriting them in place.
struct CountOffsets {
  std::size_t frame_count = 0;      // DimSize's third number
  std::size_t compressed_size = 0;  // CompressedDataSize's value; 0: not compressed
};

// The header lines before the frame lines, in PLUS's order.
// compressed_size: of the zlib stream, when the pixel block is compressed.
std::string FormatHeader(const Sequence& header, std::size_t frame_count, bool compressed,
                         std::size_t compressed_size, CountPadding padding,
                         CountOffsets* offsets = nullptr) {
  const SequencePixels& pixels = header.pixels;
  std::string out;
  AppendLine(out, "ObjectType", "Image");
  AppendLine(out, "NDims", "3");
  AppendLine(out, "BinaryData", "True");
  AppendLine(out, "BinaryDataByteOrderMSB", pixels.byte_order_msb ? "True" : "False");
  AppendLine(out, "CompressedData", compressed ? "True" : "False");
  CountOffsets where;
  if (compressed) {
    where.compressed_size = out.size() + std::strlen("CompressedDataSize = ");
    AppendLine(out, "CompressedDataSize", CountValue(compressed_size, padding));
  }
  std::string dim_size = std::to_string(pixels.width);
  dim_size += ' ';
  dim_size += std::to_string(pixels.height);
  dim_size += ' ';
  where.frame_count = out.size() + std::strlen("DimSize = ") + dim_size.size();
  dim_size += CountValue(frame_count, padding);
  AppendLine(out, "DimSize", dim_size);
  AppendLine(out, "Kinds", kKinds);
  AppendLine(out, "ElementNumberOfChannels", std::to_string(pixels.channels));
  AppendLine(out, "ElementType", pixels.element_type);
  for (const SequenceField& field : header.header_fields) {
    if (!IsValidKey(field.name) || IsInterpretedHeaderKey(field.name) ||
        field.name.substr(0, kFramePrefix.size()) == kFramePrefix) {
      FailWrite("header field '" + field.name + "' cannot be written as a free header field");
    }
    CheckValue(field.name, field.value);
    AppendLine(out, field.name, field.value);
  }
  if (offsets != nullptr) *offsets = where;
  return out;
}

// What follows the frame lines: the last header line, then the pixel bytes.
constexpr std::string_view kDataFileLine = "ElementDataFile = LOCAL\n";

void AppendPixelBlock(std::string& out, const std::vector<std::uint8_t>& block) {
  out += kDataFileLine;
  out.append(block.begin(), block.end());
}

// Writes all of `bytes` at `offset`; throws SequenceFileError naming the file.
void WriteAt(int fd, std::string_view bytes, std::size_t offset,
             const std::filesystem::path& path) {
  while (!bytes.empty()) {
    const ssize_t n = ::pwrite(fd, bytes.data(), bytes.size(), static_cast<off_t>(offset));
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) {
      throw SequenceFileError(path.string() + ": cannot write: " + std::strerror(errno));
    }
    bytes.remove_prefix(static_cast<std::size_t>(n));
    offset += static_cast<std::size_t>(n);
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Public interface.

const SequenceTransform* SequenceFrame::FindTransform(std::string_view name) const {
  for (const SequenceTransform& t : transforms) {
    if (t.name == name) return &t;
  }
  return nullptr;
}

std::optional<Rigid3> Sequence::OkTransform(std::size_t frame_index, std::string_view name) const {
  const SequenceTransform* transform = frames.at(frame_index).FindTransform(name);
  if (transform == nullptr || transform->status != PoseStatus::kOk) return std::nullopt;
  try {
    return FromMatrix(transform->matrix);
  } catch (const GeometryError& e) {
    throw SequenceFileError("frame " + std::to_string(frame_index) + ", " +
                            FrameKeyPrefix(frame_index) + std::string(name) +
                            std::string(kTransformSuffix) +
                            ": status OK but not rigid: " + e.what());
  }
}

std::optional<std::uint64_t> MetaElementSize(std::string_view element_type) {
  static const std::unordered_map<std::string_view, std::uint64_t> sizes = {
      {"MET_OTHER", 0},  {"MET_CHAR", 1},      {"MET_UCHAR", 1},      {"MET_SHORT", 2},
      {"MET_USHORT", 2}, {"MET_INT", 4},       {"MET_UINT", 4},       {"MET_LONG", 4},
      {"MET_ULONG", 4},  {"MET_LONG_LONG", 8}, {"MET_ULONG_LONG", 8}, {"MET_FLOAT", 4},
      {"MET_DOUBLE", 8}};
  const auto it = sizes.find(element_type);
  if (it == sizes.end()) return std::nullopt;
  return it->second;
}

Sequence ParseSequence(std::string_view bytes, std::string_view source_name) {
  return SequenceParser(bytes, source_name).Parse();
}

Sequence ReadSequenceFile(const std::filesystem::path& path) {
  std::string bytes;
  try {
    bytes = ReadFile(path);
  } catch (const std::runtime_error& e) {
    throw SequenceFileError(e.what());
  }
  return ParseSequence(bytes, path.string());
}

std::string FormatFrameFields(const SequenceFrame& frame, std::size_t frame_index) {
  std::string out;
  AppendFrameFields(out, frame, frame_index);
  return out;
}

std::string FormatSequence(const Sequence& sequence, const SequenceWriteOptions& options) {
  const std::vector<std::uint8_t> block =
      PixelBlock(sequence.pixels, sequence.frames.size(), sequence.pixels.bytes, options);
  std::string out = FormatHeader(sequence, sequence.frames.size(), options.compress, block.size(),
                                 CountPadding::kIgsio);
  // A tracked frame with two transforms takes about 700 bytes of text.
  out.reserve(out.size() + sequence.frames.size() * 768 + kDataFileLine.size() + block.size());
  for (std::size_t i = 0; i < sequence.frames.size(); ++i) {
    AppendFrameFields(out, sequence.frames[i], i);
  }
  AppendPixelBlock(out, block);
  return out;
}

void WriteSequenceFile(const std::filesystem::path& path, const Sequence& sequence,
                       const SequenceWriteOptions& options) {
  const std::string contents = FormatSequence(sequence, options);
  try {
    WriteFileAtomically(path, contents, /*keep_previous=*/false);
  } catch (const std::runtime_error& e) {
    throw SequenceFileError(e.what());
  }
}

SequenceWriter::SequenceWriter(std::filesystem::path path, const Sequence& header,
                               SequenceWriteOptions options)
    : path_(std::move(path)), options_(options) {
  header_.header_fields = header.header_fields;
  header_.pixels = header.pixels;
  header_.pixels.bytes.clear();
  CheckGeometry(header_.pixels);
  FormatHeader(header_, 0, false, 0, CountPadding::kFixedWidth);  // checks the header fields
  const std::optional<std::uint64_t> frame_size = PixelBlockSize(header_.pixels, 1);
  const std::optional<std::uint64_t> total = PixelBlockSize(header_.pixels, header.frames.size());
  if (!frame_size || !total || header.pixels.bytes.size() != *total) {
    FailWrite("the initial pixel block does not match its frames");
  }
  appends_in_place_ = *frame_size == 0;
  for (std::size_t i = 0; i < header.frames.size(); ++i) {
    const auto first = header.pixels.bytes.begin() + static_cast<std::ptrdiff_t>(i * *frame_size);
    Append(header.frames[i],
           std::vector<std::uint8_t>(first, first + static_cast<std::ptrdiff_t>(*frame_size)));
  }
}

SequenceWriter::~SequenceWriter() {
  if (file_.fd >= 0) ::close(file_.fd);
}

SequenceWriter::SequenceWriter(SequenceWriter&& other) noexcept
    : path_(std::move(other.path_)),
      options_(other.options_),
      header_(std::move(other.header_)),
      appends_in_place_(other.appends_in_place_),
      flushed_lines_(std::move(other.flushed_lines_)),
      unflushed_lines_(std::move(other.unflushed_lines_)),
      pixels_(std::move(other.pixels_)),
      frame_count_(other.frame_count_),
      file_(other.file_) {
  other.file_ = OnDisk{};
}

SequenceWriter& SequenceWriter::operator=(SequenceWriter&& other) noexcept {
  if (this != &other) {
    if (file_.fd >= 0) ::close(file_.fd);
    path_ = std::move(other.path_);
    options_ = other.options_;
    header_ = std::move(other.header_);
    appends_in_place_ = other.appends_in_place_;
    flushed_lines_ = std::move(other.flushed_lines_);
    unflushed_lines_ = std::move(other.unflushed_lines_);
    pixels_ = std::move(other.pixels_);
    frame_count_ = other.frame_count_;
    file_ = other.file_;
    other.file_ = OnDisk{};
  }
  return *this;
}

void SequenceWriter::Append(const SequenceFrame& frame,
                            const std::vector<std::uint8_t>& frame_pixels) {
  const std::optional<std::uint64_t> frame_size = PixelBlockSize(header_.pixels, 1);
  if (!frame_size || frame_pixels.size() != *frame_size) {
    FailWrite("frame " + std::to_string(frame_count_) + " has " +
              std::to_string(frame_pixels.size()) + " pixel bytes, expected " +
              (frame_size ? std::to_string(*frame_size) : std::string("too many")));
  }
  unflushed_lines_ += FormatFrameFields(frame, frame_count_);  // throws before appending a bad one
  pixels_.insert(pixels_.end(), frame_pixels.begin(), frame_pixels.end());
  ++frame_count_;
}

void SequenceWriter::Flush() const {
  if (file_.written && file_.frames == frame_count_) return;  // the file is up to date
  if (file_.written && appends_in_place_) {
    AppendInPlace();
  } else {
    RewriteWhole();
  }
}

void SequenceWriter::RewriteWhole() const {
  CheckPixelBytes(header_.pixels, frame_count_, pixels_);
  const std::vector<std::uint8_t> deflated =
      options_.compress ? Deflate(pixels_) : std::vector<std::uint8_t>{};
  const std::vector<std::uint8_t>& block = options_.compress ? deflated : pixels_;
  // Tracking recordings keep fixed-width counts for the in-place appends that follow; image
  // recordings are written as WriteSequenceFile writes them.
  CountOffsets offsets;
  std::string contents =
      FormatHeader(header_, frame_count_, options_.compress, block.size(),
                   appends_in_place_ ? CountPadding::kFixedWidth : CountPadding::kIgsio, &offsets);
  contents.reserve(contents.size() + flushed_lines_.size() + unflushed_lines_.size() +
                   kDataFileLine.size() + block.size());
  contents += flushed_lines_;
  contents += unflushed_lines_;
  const std::size_t tail = contents.size();
  AppendPixelBlock(contents, block);
  try {
    WriteFileAtomically(path_, contents, /*keep_previous=*/false);
  } catch (const std::runtime_error& e) {
    throw SequenceFileError(e.what());
  }
  if (appends_in_place_) {
    // Kept open for the appends; the lines written need not be kept.
    const int fd = ::open(path_.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd < 0) {
      throw SequenceFileError(path_.string() +
                              ": cannot open for appending: " + std::strerror(errno));
    }
    file_ = OnDisk{true, fd, frame_count_, tail, offsets.frame_count, offsets.compressed_size};
  } else {
    flushed_lines_ += unflushed_lines_;  // the next flush writes them again
    file_ = OnDisk{true, -1, frame_count_, tail, 0, 0};
  }
  unflushed_lines_.clear();
}

void SequenceWriter::AppendInPlace() const {
  // Tracking only (no pixel bytes; compressed, the empty block's few bytes of zlib stream): the
  // tail is written from the old ElementDataFile line on (the new frame lines, ElementDataFile,
  // the pixel block), then the fixed-width counts in the header.
  const std::vector<std::uint8_t> block =
      PixelBlock(header_.pixels, frame_count_, pixels_, options_);
  std::string tail = unflushed_lines_;
  AppendPixelBlock(tail, block);
  WriteAt(file_.fd, tail, file_.tail, path_);
  if (::ftruncate(file_.fd, static_cast<off_t>(file_.tail + tail.size())) != 0) {
    throw SequenceFileError(path_.string() +
                            ": cannot set the file's size: " + std::strerror(errno));
  }
  WriteAt(file_.fd, CountValue(frame_count_, CountPadding::kFixedWidth), file_.frame_count, path_);
  if (file_.compressed_size != 0) {
    WriteAt(file_.fd, CountValue(block.size(), CountPadding::kFixedWidth), file_.compressed_size,
            path_);
  }
  if (::fdatasync(file_.fd) != 0) {
    throw SequenceFileError(path_.string() + ": cannot sync: " + std::strerror(errno));
  }
  // Only now is the file consistent with the new frames; a failure above leaves the record as it
  // was, so the next flush writes the same tail again.
  file_.tail += unflushed_lines_.size();
  file_.frames = frame_count_;
  unflushed_lines_.clear();
}

}  // namespace ostnav
