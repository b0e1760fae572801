#pragma once
// Replies that identify the device during bring-up (API Guide pp.44, 158-159): APIREV
// ("G.001.004") and VER (LF-separated lines such as "Freeze Tag: Polaris Vega 008").

#include "ndi/decode_error.h"

#include <string>
#include <string_view>
#include <vector>

namespace ostnav::ndi {

struct ApiRevision {
  char family = 'G';  // G for Polaris; major >= 3 is a Vega (BX2, streaming)
  int major = 0;
  int minor = 0;
  friend bool operator==(const ApiRevision&, const ApiRevision&) = default;
};

// "G.001.004" + CRC + CR -> {G, 1, 4}.
Result<ApiRevision> DecodeApiRevReply(std::string_view frame);
// Throws RefusedInput when major or minor is outside 0-999.
std::string EncodeApiRevReply(const ApiRevision& revision);

struct VersionInfo {
  std::vector<std::string> lines;  // every line of the reply, LFs removed
  // The text after "Freeze Tag:" with the leading space kept, as scikit-surgery compares it
  // (" Polaris Vega 008"); empty if no such line.
  std::string freeze_tag;
};

// VER 0-4: lines each ending in LF; VER 5: the bare revision ("012"), one line.
Result<VersionInfo> DecodeVerReply(std::string_view frame);
// Joins `lines` with a LF after each one, as the device does for VER 0-4.
std::string EncodeVerReply(const std::vector<std::string>& lines);

}  // namespace ostnav::ndi
