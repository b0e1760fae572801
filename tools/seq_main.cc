// ostnav-seq: look at and convert PLUS sequence metafiles (.igs.mha).
//
//   ostnav-seq info FILE [--json]
//   ostnav-seq convert IN OUT [--compress|--no-compress]
//   ostnav-seq recover IN OUT
//   ostnav-seq --help
//
// Exit codes: 0 success, 1 a file that cannot be read or written, 2 a wrong command line.
#include "core/pose_status.h"
#include "core/sequence_file.h"
#include "core/sequence_recovery.h"
#include "tools/cli/options.h"

#include <nlohmann/json.hpp>

#include <filesystem>
#include <iostream>
#include <map>
#include <optional>
#include <string>
#include <system_error>
#include <vector>

namespace {

constexpr const char* kUsage = R"(usage:
  ostnav-seq info FILE [--json]
      frames, time span and mean rate, each transform with its counts per status, the other
      per-frame fields and the header fields.
  ostnav-seq convert IN OUT [--compress|--no-compress]
      rewrites IN as OUT in PLUS's layout (numbers in shortest round-trip form); the pixel
      block is written raw unless --compress is given.
  ostnav-seq recover IN OUT
      a tracking recording cut short (its writer died inside a flush): every frame whose lines
      are complete, written to OUT (IN is not touched); says what was wrong and what was kept.
  ostnav-seq --help
exit codes: 0 ok, 1 bad or unreadable file, 2 wrong command line
)";

int UsageError(const std::string& problem) {
  std::cerr << "ostnav-seq: " << problem << "\n" << kUsage;
  return 2;
}

// What `info` reports, gathered once and printed as text or JSON.
struct Summary {
  std::size_t frames = 0;
  double first_timestamp_s = 0;
  double last_timestamp_s = 0;
  // transform name -> status name -> count, transforms in order of first appearance.
  std::vector<std::string> transform_order;
  std::map<std::string, std::map<std::string, std::size_t>> status_counts;
  std::vector<std::string> field_order;  // other per-frame fields, in order of first appearance
  std::map<std::string, std::size_t> field_counts;
};

Summary Summarize(const ostnav::Sequence& sequence) {
  Summary s;
  s.frames = sequence.frames.size();
  if (s.frames > 0) {
    s.first_timestamp_s = sequence.frames.front().timestamp_s;
    s.last_timestamp_s = sequence.frames.back().timestamp_s;
  }
  for (const ostnav::SequenceFrame& frame : sequence.frames) {
    for (const ostnav::SequenceTransform& t : frame.transforms) {
      if (s.status_counts.count(t.name) == 0) s.transform_order.push_back(t.name);
      ++s.status_counts[t.name][std::string(ostnav::ToString(t.status))];
    }
    for (const ostnav::SequenceField& field : frame.fields) {
      if (s.field_counts.count(field.name) == 0) s.field_order.push_back(field.name);
      ++s.field_counts[field.name];
    }
  }
  return s;
}

double Span(const Summary& s) {
  return s.last_timestamp_s - s.first_timestamp_s;
}
// Frames per second over the span; 0 when there is no span to divide by.
double MeanRate(const Summary& s) {
  return (s.frames > 1 && Span(s) > 0) ? static_cast<double>(s.frames - 1) / Span(s) : 0.0;
}

void PrintText(const std::string& path, const ostnav::Sequence& sequence, const Summary& s) {
  std::cout << path << "\n"
            << "  frames: " << s.frames << "\n"
            << "  time: " << ostnav::FormatShortest(s.first_timestamp_s) << " to "
            << ostnav::FormatShortest(s.last_timestamp_s) << " s (span "
            << ostnav::FormatShortest(Span(s)) << " s, mean rate "
            << ostnav::FormatShortest(MeanRate(s)) << " Hz)\n"
            << "  pixels: " << sequence.pixels.width << " x " << sequence.pixels.height << " "
            << sequence.pixels.element_type << ", " << sequence.pixels.bytes.size() << " bytes\n"
            << "  transforms:\n";
  for (const std::string& name : s.transform_order) {
    std::cout << "    " << name << ":";
    for (const auto& [status, count] : s.status_counts.at(name)) {
      std::cout << " " << status << " " << count;
    }
    std::cout << "\n";
  }
  std::cout << "  other frame fields:\n";
  for (const std::string& name : s.field_order) {
    std::cout << "    " << name << " (" << s.field_counts.at(name) << " frames)\n";
  }
  std::cout << "  header fields:\n";
  for (const ostnav::SequenceField& field : sequence.header_fields) {
    std::cout << "    " << field.name << " = " << field.value << "\n";
  }
}

void PrintJson(const std::string& path, const ostnav::Sequence& sequence, const Summary& s) {
  nlohmann::ordered_json j;
  j["file"] = path;
  j["frames"] = s.frames;
  j["first_timestamp_s"] = s.first_timestamp_s;
  j["last_timestamp_s"] = s.last_timestamp_s;
  j["span_s"] = Span(s);
  j["mean_rate_hz"] = MeanRate(s);
  j["pixels"] = {{"width", sequence.pixels.width},
                 {"height", sequence.pixels.height},
                 {"element_type", sequence.pixels.element_type},
                 {"bytes", sequence.pixels.bytes.size()}};
  j["transforms"] = nlohmann::ordered_json::array();
  for (const std::string& name : s.transform_order) {
    j["transforms"].push_back({{"name", name}, {"status_counts", s.status_counts.at(name)}});
  }
  j["frame_fields"] = nlohmann::ordered_json::array();
  for (const std::string& name : s.field_order) {
    j["frame_fields"].push_back({{"name", name}, {"frames", s.field_counts.at(name)}});
  }
  j["header_fields"] = nlohmann::ordered_json::object();
  for (const ostnav::SequenceField& field : sequence.header_fields) {
    j["header_fields"][field.name] = field.value;
  }
  std::cout << j.dump(2) << "\n";
}

// Parses a command's options; nullopt after printing the usage for --help.
std::optional<ostnav::cli::ParsedOptions> ParseCommand(const ostnav::cli::OptionSet& options,
                                                       const std::vector<std::string>& args) {
  ostnav::cli::ParsedOptions parsed = options.Parse(args);
  if (!parsed.help()) return parsed;
  std::cout << kUsage;
  return std::nullopt;
}

int Info(const std::vector<std::string>& args) {
  ostnav::cli::OptionSet options;
  options.Positionals("FILE", 1, 1).Flag("--json", "print one JSON object");
  const auto parsed = ParseCommand(options, args);
  if (!parsed) return 0;
  const std::string path = parsed->positionals().front();
  const bool json = parsed->Flag("--json");
  const ostnav::Sequence sequence = ostnav::ReadSequenceFile(path);
  const Summary summary = Summarize(sequence);
  if (json) {
    PrintJson(path, sequence, summary);
  } else {
    PrintText(path, sequence, summary);
  }
  return 0;
}

int Convert(const std::vector<std::string>& args) {
  ostnav::cli::OptionSet declared;
  declared.Positionals("IN OUT", 2, 2)
      .Flag("--compress", "compress the pixel block")
      .Flag("--no-compress", "write the pixel block raw (the default)");
  const auto parsed = ParseCommand(declared, args);
  if (!parsed) return 0;
  if (parsed->Flag("--compress") && parsed->Flag("--no-compress"))
    return UsageError("give --compress or --no-compress, not both");
  const bool compress = parsed->Flag("--compress");
  const std::vector<std::string>& paths = parsed->positionals();
  const ostnav::Sequence sequence = ostnav::ReadSequenceFile(paths[0]);
  ostnav::SequenceWriteOptions options;
  options.compress = compress;
  ostnav::WriteSequenceFile(paths[1], sequence, options);
  std::cout << "wrote " << paths[1] << ": " << sequence.frames.size() << " frames"
            << (options.compress ? ", compressed" : "") << "\n";
  return 0;
}

int Recover(const std::vector<std::string>& args) {
  ostnav::cli::OptionSet options;
  options.Positionals("IN OUT", 2, 2);
  const auto parsed = ParseCommand(options, args);
  if (!parsed) return 0;
  const std::vector<std::string>& paths = parsed->positionals();
  std::error_code same_error;
  if (paths[0] == paths[1] || std::filesystem::equivalent(paths[0], paths[1], same_error)) {
    return UsageError("recover writes a new file: OUT must not be IN");
  }
  const ostnav::RecoveredSequence recovered = ostnav::RecoverSequenceFile(paths[0]);
  if (recovered.intact) {
    std::cout << paths[0] << " reads as it is (" << recovered.sequence.frames.size()
              << " frames): nothing to recover\n";
  } else {
    std::cout << paths[0] << ": " << recovered.problem << "\nrecovered "
              << recovered.sequence.frames.size() << " frames";
    if (recovered.frames_dropped > 0) {
      std::cout << "; " << recovered.frames_dropped << " cut short by the crash dropped";
    }
    std::cout << "\n";
  }
  ostnav::WriteSequenceFile(paths[1], recovered.sequence);
  std::cout << "wrote " << paths[1] << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  const std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) return UsageError("no command");
  if (args[0] == "--help" || args[0] == "-h" || args[0] == "help") {
    std::cout << kUsage;
    return 0;
  }
  const std::vector<std::string> rest(args.begin() + 1, args.end());
  try {
    if (args[0] == "info") return Info(rest);
    if (args[0] == "convert") return Convert(rest);
    if (args[0] == "recover") return Recover(rest);
  } catch (const ostnav::cli::UsageError& e) {
    return UsageError(args[0] + ": " + e.what());
  } catch (const std::exception& e) {
    std::cerr << "ostnav-seq: " << e.what() << "\n";
    return 1;
  }
  return UsageError("unknown command " + args[0]);
}
