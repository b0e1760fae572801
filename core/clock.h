#pragma once
// Time. One monotonic clock for the whole process: seconds since the process started, never
// stepping back when the wall clock is adjusted. Wall time is used only to export timestamps
// (OpenIGTLink's 32.32 format counts seconds since the Unix epoch).

#include <cstdint>

namespace ostnav {

// Seconds on the process clock (std::chrono::steady_clock, zero at the first call in the process).
double NowSeconds();

// The Unix time (s) that corresponds to a process-clock time; the offset is sampled once, so
// exported timestamps advance with the monotonic clock.
double UnixSecondsFromProcessSeconds(double process_s);
double ProcessSecondsFromUnixSeconds(double unix_s);

// OpenIGTLink timestamp: the high 32 bits are whole seconds, the low 32 bits the fraction of a
// second in units of 2^-32 s. Negative times and times past 2106 cannot be represented: clamped.
std::uint64_t ToIgtlTimestamp(double seconds);
double FromIgtlTimestamp(std::uint64_t timestamp);

}  // namespace ostnav
