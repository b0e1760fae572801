// The process clock and OpenIGTLink's 32.32 fixed-point timestamps.
#include "core/clock.h"

#include <gtest/gtest.h>

#include <chrono>
#include <thread>

namespace ostnav {
namespace {

TEST(Clock, IsMonotonic) {
  double previous = NowSeconds();
  for (int i = 0; i < 10000; ++i) {
    const double now = NowSeconds();
    ASSERT_GE(now, previous);
    previous = now;
  }
  const double before = NowSeconds();
  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_GE(NowSeconds() - before, 0.004);
}

TEST(Clock, ProcessAndUnixTimeConvertBothWays) {
  const double t = NowSeconds();
  const double unix_s = UnixSecondsFromProcessSeconds(t);
  EXPECT_GT(unix_s, 1.7e9);  // after 2023
  EXPECT_NEAR(ProcessSecondsFromUnixSeconds(unix_s), t, 1e-6);
  const double wall =
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  EXPECT_NEAR(unix_s, wall, 1.0);
}

TEST(IgtlTimestamp, HighWordIsSecondsLowWordIsFraction) {
  EXPECT_EQ(ToIgtlTimestamp(1.5), (std::uint64_t{1} << 32) | 0x80000000u);
  EXPECT_EQ(ToIgtlTimestamp(0.25), std::uint64_t{0x40000000u});
  EXPECT_EQ(ToIgtlTimestamp(1700000000.0), std::uint64_t{1700000000} << 32);
  EXPECT_DOUBLE_EQ(FromIgtlTimestamp((std::uint64_t{7} << 32) | 0xC0000000u), 7.75);
}

TEST(IgtlTimestamp, RoundTripsToTheResolutionOfTheFormat) {
  // 2^-32 s is about 0.23 ns; a double near 1.7e9 s resolves about 0.24 us, so the round trip is
  // limited by the double, not the format.
  for (double t : {0.001, 12.345678, 1765584000.123456}) {
    EXPECT_NEAR(FromIgtlTimestamp(ToIgtlTimestamp(t)), t, 1e-6) << t;
  }
  // A fraction that rounds up to a whole second carries.
  EXPECT_EQ(ToIgtlTimestamp(2.9999999999999), std::uint64_t{3} << 32);
}

TEST(IgtlTimestamp, ClampsWhatCannotBeRepresented) {
  EXPECT_EQ(ToIgtlTimestamp(-1.0), 0u);
  EXPECT_EQ(ToIgtlTimestamp(1e12), ~std::uint64_t{0});
}

}  // namespace
}  // namespace ostnav
