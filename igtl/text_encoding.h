#pragma once
// Character encodings of OpenIGTLink text (STRING and COMMAND bodies, metadata values), named by
// their IANA MIBenum numbers as the protocol does. Only the two that PLUS and 3D Slicer use are
// checked; other numbers are carried through as opaque bytes.

#include <cstdint>
#include <string>
#include <string_view>

namespace ostnav::igtl {

inline constexpr std::uint16_t kEncodingUsAscii = 3;  // 7-bit ASCII; the protocol's default
inline constexpr std::uint16_t kEncodingUtf8 = 106;

// Empty if `bytes` are valid text in `encoding` (always empty for encodings other than US-ASCII
// and UTF-8); otherwise the reason with the offset of the first bad byte.
std::string TextEncodingProblem(std::uint16_t encoding, std::string_view bytes);

}  // namespace ostnav::igtl
