#include "core/clock.h"

#include <chrono>
#include <cmath>

namespace ostnav {
namespace {

struct Origin {
  std::chrono::steady_clock::time_point steady = std::chrono::steady_clock::now();
  double unix_s =
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
};

const Origin& ProcessOrigin() {
  static const Origin origin;
  return origin;
}

}  // namespace

double NowSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - ProcessOrigin().steady)
      .count();
}

double UnixSecondsFromProcessSeconds(double process_s) {
  return ProcessOrigin().unix_s + process_s;
}

double ProcessSecondsFromUnixSeconds(double unix_s) {
  return unix_s - ProcessOrigin().unix_s;
}

std::uint64_t ToIgtlTimestamp(double seconds) {
  if (!(seconds > 0)) return 0;
  constexpr double kMax = 4294967295.0;
  if (seconds >= kMax + 1.0) return ~std::uint64_t{0};
  double whole = std::floor(seconds);
  // Round the fraction to the nearest 2^-32 s; carry into the seconds when it rounds up to 1.
  double fraction = std::round((seconds - whole) * 4294967296.0);
  if (fraction >= 4294967296.0) {
    fraction = 0;
    whole += 1;
  }
  return (static_cast<std::uint64_t>(whole) << 32) | static_cast<std::uint64_t>(fraction);
}

double FromIgtlTimestamp(std::uint64_t timestamp) {
  const double whole = static_cast<double>(timestamp >> 32);
  const double fraction = static_cast<double>(timestamp & 0xffffffffu) / 4294967296.0;
  return whole + fraction;
}

}  // namespace ostnav
