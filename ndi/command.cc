#include "ndi/command.h"

#include "ndi/crc16.h"
#include "ndi/text_fields.h"

#include <stdexcept>

namespace ostnav::ndi {
namespace {

bool IsNameCharacter(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9');
}

char Upper(char c) {
  return (c >= 'a' && c <= 'z') ? static_cast<char>(c - 'a' + 'A') : c;
}

}  // namespace

std::string FormatCommand(std::string_view name, std::string_view parameters, CommandForm form) {
  if (name.empty()) throw std::invalid_argument("NDI command: empty name");
  for (const char c : name) {
    if (!IsNameCharacter(c)) {
      throw std::invalid_argument("NDI command \"" + std::string(name) +
                                  "\": name must be letters and digits");
    }
  }
  if (parameters.find('\r') != std::string_view::npos) {
    throw std::invalid_argument("NDI command " + std::string(name) + ": CR inside the parameters");
  }
  std::string line;
  line.reserve(name.size() + parameters.size() + 6);
  line.append(name);
  if (form == CommandForm::kWithCrc) {
    line.push_back(':');
    line.append(parameters);
    line.append(Crc16Hex(Crc16(line)));
  } else {
    line.push_back(' ');
    line.append(parameters);
  }
  line.push_back('\r');
  return line;
}

Result<Command> ParseCommand(std::string_view line) {
  if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
  if (line.find('\r') != std::string_view::npos) {
    return Malformed("command: CR inside the line at offset " + std::to_string(line.find('\r')));
  }
  std::size_t name_end = 0;
  while (name_end < line.size() && IsNameCharacter(line[name_end])) ++name_end;
  if (name_end == 0) return Malformed("command: does not start with a command name");

  Command command;
  command.name.reserve(name_end);
  for (std::size_t i = 0; i < name_end; ++i) command.name.push_back(Upper(line[i]));

  if (name_end == line.size()) {
    command.form = CommandForm::kBare;
    return command;
  }
  const char separator = line[name_end];
  if (separator == ' ') {
    command.form = CommandForm::kSpace;
    command.parameters = std::string(line.substr(name_end + 1));
    return command;
  }
  if (separator != ':') {
    return Malformed("command " + command.name + ": expected ':' or ' ' after the name, got byte " +
                     std::to_string(static_cast<unsigned char>(separator)));
  }
  command.form = CommandForm::kWithCrc;
  if (line.size() < name_end + 1 + 4) {
    return Truncated("command " + command.name + ": no room for the 4 CRC digits after ':'");
  }
  const std::string_view covered = line.substr(0, line.size() - 4);
  detail::TextCursor crc_field(line.substr(line.size() - 4), "command CRC");
  const Result<std::uint64_t> sent = crc_field.Hex(4);
  if (!sent) {
    return BadCrc("command " + command.name + ": the last 4 characters \"" +
                  std::string(line.substr(line.size() - 4)) + "\" are not a hex CRC");
  }
  const std::uint16_t computed = Crc16(covered);
  if (computed != sent.value()) {
    return BadCrc("command " + command.name + ": CRC " + std::string(line.substr(line.size() - 4)) +
                  " does not match (computed " + Crc16Hex(computed) + ")");
  }
  command.parameters = std::string(covered.substr(name_end + 1));
  return command;
}

}  // namespace ostnav::ndi
