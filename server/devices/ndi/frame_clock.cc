#include "server/devices/ndi/frame_clock.h"

namespace ostnav::server {

double FrameClock::Add(std::uint32_t frame_number, double host_receive_s) {
  if (!samples_.empty() && frame_number < samples_.back().frame_number) samples_.clear();
  samples_.push_back({frame_number, host_receive_s});
  if (samples_.size() > kWindow) samples_.pop_front();
  if (samples_.size() < 3) return host_receive_s;

  // Least squares of host time on frame number, centred on the first sample so the sums stay
  // small (frame numbers reach 2^32, host times grow all day).
  const double frame0 = samples_.front().frame_number;
  const double host0 = samples_.front().host_s;
  double sum_f = 0, sum_t = 0, sum_ff = 0, sum_ft = 0;
  for (const Sample& s : samples_) {
    const double f = s.frame_number - frame0;
    const double t = s.host_s - host0;
    sum_f += f;
    sum_t += t;
    sum_ff += f * f;
    sum_ft += f * t;
  }
  const double n = static_cast<double>(samples_.size());
  const double variance = sum_ff - sum_f * sum_f / n;
  if (variance <= 0) return host_receive_s;
  const double seconds_per_frame = (sum_ft - sum_f * sum_t / n) / variance;
  const double intercept = (sum_t - seconds_per_frame * sum_f) / n;
  return host0 + intercept + seconds_per_frame * (frame_number - frame0);
}

}  // namespace ostnav::server
