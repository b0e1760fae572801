#include "igtl/text_encoding.h"

namespace ostnav::igtl {
namespace {

std::string AsciiProblem(std::string_view bytes) {
  for (std::size_t i = 0; i < bytes.size(); ++i) {
    if (static_cast<unsigned char>(bytes[i]) >= 0x80) {
      return "byte " + std::to_string(i) + " is not US-ASCII (>= 0x80)";
    }
  }
  return {};
}

// RFC 3629: no overlong forms, no surrogates (U+D800..U+DFFF), nothing above U+10FFFF.
std::string Utf8Problem(std::string_view bytes) {
  std::size_t i = 0;
  while (i < bytes.size()) {
    const unsigned char lead = static_cast<unsigned char>(bytes[i]);
    int continuation = 0;
    std::uint32_t code_point = 0;
    std::uint32_t minimum = 0;
    if (lead < 0x80) {
      ++i;
      continue;
    } else if ((lead & 0xE0) == 0xC0) {
      continuation = 1, code_point = lead & 0x1F, minimum = 0x80;
    } else if ((lead & 0xF0) == 0xE0) {
      continuation = 2, code_point = lead & 0x0F, minimum = 0x800;
    } else if ((lead & 0xF8) == 0xF0) {
      continuation = 3, code_point = lead & 0x07, minimum = 0x10000;
    } else {
      return "byte " + std::to_string(i) + " is not a UTF-8 lead byte";
    }
    if (i + static_cast<std::size_t>(continuation) >= bytes.size()) {
      return "UTF-8 sequence at byte " + std::to_string(i) + " is cut off by the end";
    }
    for (int k = 1; k <= continuation; ++k) {
      const unsigned char c = static_cast<unsigned char>(bytes[i + static_cast<std::size_t>(k)]);
      if ((c & 0xC0) != 0x80) {
        return "UTF-8 sequence at byte " + std::to_string(i) + " lacks a continuation byte";
      }
      code_point = (code_point << 6) | (c & 0x3F);
    }
    if (code_point < minimum || code_point > 0x10FFFF ||
        (code_point >= 0xD800 && code_point <= 0xDFFF)) {
      return "UTF-8 sequence at byte " + std::to_string(i) + " is not a valid code point";
    }
    i += static_cast<std::size_t>(continuation) + 1;
  }
  return {};
}

}  // namespace

std::string TextEncodingProblem(std::uint16_t encoding, std::string_view bytes) {
  if (encoding == kEncodingUsAscii) return AsciiProblem(bytes);
  if (encoding == kEncodingUtf8) return Utf8Problem(bytes);
  return {};
}

}  // namespace ostnav::igtl
