#include "server/devices/ndi/frame_clock.h"

#include <algorithm>

namespace ostnav::server {

double FrameClock::Add(std::uint32_t frame_number, double host_receive_s) {
  if (!samples_.empty() && frame_number < samples_.back().frame_number) Reset();
  samples_.push_back({frame_number, host_receive_s});
  if (samples_.size() > kWindow) samples_.pop_front();
  if (samples_.size() < 3) return Remember(frame_number, host_receive_s);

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
  if (variance <= 0) return Remember(frame_number, host_receive_s);
  const double seconds_per_frame = (sum_ft - sum_f * sum_t / n) / variance;
  // The lower envelope: the line through the sample that arrived with the least delay.
  double intercept = samples_.front().host_s - host0;
  for (const Sample& s : samples_) {
    intercept =
        std::min(intercept, (s.host_s - host0) - seconds_per_frame * (s.frame_number - frame0));
  }
  double date_s = host0 + intercept + seconds_per_frame * (frame_number - frame0);
  // The envelope drops when a frame arrives with less delay than any before it (in the first
  // poll cycle, mostly). Consecutive dates still advance by at least kMinAdvance of the frame
  // step, so that nothing downstream sees two frames at (nearly) one instant: the drop is caught
  // up over a few frames.
  if (have_last_date_ && frame_number > last_frame_) {
    date_s = std::max(
        date_s, last_date_s_ + kMinAdvance * seconds_per_frame * (frame_number - last_frame_));
  }
  return Remember(frame_number, std::min(date_s, host_receive_s));
}

double FrameClock::Remember(std::uint32_t frame_number, double date_s) {
  have_last_date_ = true;
  last_frame_ = frame_number;
  last_date_s_ = date_s;
  return date_s;
}

}  // namespace ostnav::server
