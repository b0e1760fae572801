#pragma once
// Commands, both directions.
//
// Host side: format a command in one of the two forms the API Guide defines (p.13):
//   kWithCrc  "TX:0801C19B\r"  name, colon, parameters, CRC of everything before it, CR
//   kSpace    "TX 0801\r"      name, space, parameters, CR, no CRC
// Device side (simulator): parse a received line in either form, and in the bare form "INIT\r"
// that PLUS and ndicapi also send. Command names are returned in upper case (the device is
// case-insensitive); parameters are returned as sent (user-parameter names and values are
// case-sensitive).

#include "ndi/decode_error.h"

#include <string>
#include <string_view>

namespace ostnav::ndi {

enum class CommandForm {
  kWithCrc,  // "NAME:params" + CRC + CR (NDI's recommended form; ndicapi, PLUS, scikit-surgery)
  kSpace,    // "NAME params" + CR (sawNDITracker, NDI's sample, KUKA)
  kBare,     // "NAME" + CR: no colon, no space, no CRC (only ever received, never formatted)
};

// "TX", "0801", kWithCrc -> "TX:0801C19B\r". `name` must be letters and digits and `parameters`
// must not contain CR; otherwise std::invalid_argument. kBare is formatted as kSpace.
std::string FormatCommand(std::string_view name, std::string_view parameters = {},
                          CommandForm form = CommandForm::kWithCrc);

struct Command {
  std::string name;        // upper case: "TX", "PHINF", "BX2"
  std::string parameters;  // as sent, CRC removed: "0801", "0A0021", "Param.Tracking.Foo=1"
  CommandForm form = CommandForm::kWithCrc;
};

// Parses one received command line, with or without its trailing CR. Errors: kBadCrc when a
// colon form's CRC does not match (the device answers ERROR04), kTruncated when a colon form is
// too short to hold a CRC, kMalformed for an empty or non-alphanumeric name or a CR inside.
Result<Command> ParseCommand(std::string_view line);

}  // namespace ostnav::ndi
