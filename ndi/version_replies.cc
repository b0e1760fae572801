#include "ndi/version_replies.h"

#include <cstdio>
#include "core/refused_input.h"
#include "ndi/reply.h"

namespace ostnav::ndi {

Result<ApiRevision> DecodeApiRevReply(std::string_view frame) {
  const Result<AsciiReply> ascii = DecodeAsciiReply(frame);
  if (!ascii) return ascii.error();
  const std::string_view text = ascii->text;
  // F.MMM.mmm: a family letter and two 3-digit decimal numbers.
  if (text.size() != 9 || text[1] != '.' || text[5] != '.') {
    return Malformed("APIREV reply: expected F.MMM.mmm, got \"" + std::string(text.substr(0, 20)) +
                     "\"");
  }
  ApiRevision revision;
  revision.family = text[0];
  for (const std::size_t start : {std::size_t{2}, std::size_t{6}}) {
    int value = 0;
    for (std::size_t i = start; i < start + 3; ++i) {
      if (text[i] < '0' || text[i] > '9') {
        return Malformed("APIREV reply: non-digit at offset " + std::to_string(i));
      }
      value = value * 10 + (text[i] - '0');
    }
    (start == 2 ? revision.major : revision.minor) = value;
  }
  return revision;
}

std::string EncodeApiRevReply(const ApiRevision& revision) {
  if (revision.major < 0 || revision.major > 999 || revision.minor < 0 || revision.minor > 999) {
    throw RefusedInput("APIREV reply: major and minor must be 0-999");
  }
  char text[32];
  std::snprintf(text, sizeof text, "%c.%03d.%03d", revision.family, revision.major, revision.minor);
  return FormatAsciiReply(text);
}

Result<VersionInfo> DecodeVerReply(std::string_view frame) {
  const Result<AsciiReply> ascii = DecodeAsciiReply(frame);
  if (!ascii) return ascii.error();
  VersionInfo info;
  std::string_view rest = ascii->text;
  while (!rest.empty()) {
    const std::size_t lf = rest.find('\n');
    const std::string_view line = rest.substr(0, lf);
    info.lines.emplace_back(line);
    constexpr std::string_view kFreezeTag = "Freeze Tag:";
    if (line.starts_with(kFreezeTag)) info.freeze_tag = std::string(line.substr(kFreezeTag.size()));
    if (lf == std::string_view::npos) break;
    rest.remove_prefix(lf + 1);
  }
  return info;
}

std::string EncodeVerReply(const std::vector<std::string>& lines) {
  std::string text;
  for (const std::string& line : lines) {
    text.append(line);
    text.push_back('\n');
  }
  return FormatAsciiReply(text);
}

}  // namespace ostnav::ndi
