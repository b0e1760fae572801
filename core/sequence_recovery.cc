#include "core/sequence_recovery.h"

#include <fstream>
#include <iterator>
#include <optional>
#include <sstream>
#include <vector>

namespace ostnav {
namespace {

constexpr std::string_view kFramePrefix = "Seq_Frame";

std::string_view Trim(std::string_view text) {
  while (!text.empty() && (text.front() == ' ' || text.front() == '\t')) text.remove_prefix(1);
  while (!text.empty() && (text.back() == ' ' || text.back() == '\t' || text.back() == '\r'))
    text.remove_suffix(1);
  return text;
}

std::string_view KeyOf(std::string_view line) {
  const std::size_t equals = line.find('=');
  return equals == std::string_view::npos ? std::string_view() : Trim(line.substr(0, equals));
}

// The frame index of a `Seq_FrameNNNN_Key` key; nullopt for a header key.
std::optional<std::size_t> FrameIndexOf(std::string_view key) {
  if (key.substr(0, kFramePrefix.size()) != kFramePrefix) return std::nullopt;
  std::size_t index = 0, k = kFramePrefix.size();
  if (k >= key.size() || key[k] < '0' || key[k] > '9') return std::nullopt;
  for (; k < key.size() && key[k] >= '0' && key[k] <= '9'; ++k) {
    index = index * 10 + static_cast<std::size_t>(key[k] - '0');
  }
  return index;
}

[[noreturn]] void Refuse(std::string_view source, const std::string& why) {
  std::string message(source);
  message += ": cannot recover: ";
  message += why;
  throw SequenceFileError(message);
}

}  // namespace

RecoveredSequence RecoverSequence(std::string_view bytes, std::string_view source_name) {
  RecoveredSequence recovered;
  try {
    recovered.sequence = ParseSequence(bytes, source_name);
    recovered.intact = true;
    return recovered;
  } catch (const SequenceFileError& error) {
    recovered.problem = error.what();
  }

  // Whole lines only: a crash may have cut the last one.
  std::vector<std::string_view> header, frame_lines;
  std::vector<std::size_t> frame_of_line;
  std::size_t pos = 0;
  while (pos < bytes.size()) {
    const std::size_t end = bytes.find('\n', pos);
    if (end == std::string_view::npos) break;  // a partial last line
    const std::string_view line = bytes.substr(pos, end - pos);
    pos = end + 1;
    const std::string_view key = KeyOf(line);
    // Once the frames have begun, the first line that does not continue them is where the
    // crash tore the file (e.g. new lines written over part of the old ElementDataFile line).
    if (!frame_lines.empty() && key != "ElementDataFile") {
      const std::optional<std::size_t> frame = FrameIndexOf(key);
      if (!frame || *frame < frame_of_line.back() || *frame > frame_of_line.back() + 1) break;
    }
    if (key.empty()) Refuse(source_name, "a line that is not 'Key = Value': " + std::string(line));
    if (key == "ElementDataFile") {
      if (pos < bytes.size()) {
        Refuse(source_name,
               "it holds pixel data after ElementDataFile (only tracking "
               "recordings can be recovered)");
      }
      break;  // written before the crash; written again below
    }
    if (const std::optional<std::size_t> frame = FrameIndexOf(key)) {
      frame_lines.push_back(line);
      frame_of_line.push_back(*frame);
    } else {
      if (!frame_lines.empty()) Refuse(source_name, "a header line after the frames");
      header.push_back(line);
    }
  }

  // Frames in order 0, 1, 2, ...; the last may be cut (fewer lines than the one before).
  std::vector<std::size_t> lines_per_frame;
  for (std::size_t i = 0; i < frame_of_line.size(); ++i) {
    const std::size_t frame = frame_of_line[i];
    if (frame == lines_per_frame.size()) {
      lines_per_frame.push_back(0);
    } else if (frame + 1 != lines_per_frame.size()) {
      Refuse(source_name, "frame lines out of order (frame " + std::to_string(frame) + ")");
    }
    ++lines_per_frame.back();
  }
  std::size_t kept = lines_per_frame.size();
  if (kept >= 2 && lines_per_frame[kept - 1] < lines_per_frame[kept - 2]) --kept;
  recovered.frames_dropped = lines_per_frame.size() - kept;

  std::string text;
  bool dim_size = false;
  for (const std::string_view line : header) {
    if (KeyOf(line) != "DimSize") {
      text.append(line);
      text += '\n';
      continue;
    }
    std::istringstream sizes{std::string(Trim(line.substr(line.find('=') + 1)))};
    std::size_t width = 0, height = 0, frames = 0;
    if (!(sizes >> width >> height >> frames)) Refuse(source_name, "DimSize is damaged");
    if (width * height != 0) {
      Refuse(source_name, "it holds images (DimSize " + std::to_string(width) + " x " +
                              std::to_string(height) + "): only tracking recordings");
    }
    text += "DimSize = 0 0 ";
    text += std::to_string(kept);
    text += '\n';
    dim_size = true;
  }
  if (!dim_size) Refuse(source_name, "the header has no DimSize (the header itself is damaged)");
  std::size_t line_index = 0;
  for (std::size_t frame = 0; frame < kept; ++frame) {
    for (std::size_t k = 0; k < lines_per_frame[frame]; ++k) {
      text.append(frame_lines[line_index++]);
      text += '\n';
    }
  }
  text += "ElementDataFile = LOCAL\n";
  try {
    recovered.sequence = ParseSequence(text, source_name);
  } catch (const SequenceFileError& error) {
    Refuse(source_name, std::string("what is left does not read either: ") + error.what());
  }
  return recovered;
}

RecoveredSequence RecoverSequenceFile(const std::filesystem::path& path) {
  std::ifstream file(path, std::ios::binary);
  if (!file) throw SequenceFileError(path.string() + ": cannot be opened");
  const std::string bytes((std::istreambuf_iterator<char>(file)), std::istreambuf_iterator<char>());
  return RecoverSequence(bytes, path.string());
}

}  // namespace ostnav
