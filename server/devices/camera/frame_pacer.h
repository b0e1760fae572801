#pragma once
// Paces a recorded source (a video file, an image folder) at its frame rate: Wait() sleeps until
// the next frame is due. When the consumer falls behind, frames are not bunched up to catch up:
// the schedule restarts from now.

#include "core/clock.h"

#include <chrono>
#include <thread>

namespace ostnav::server {

class FramePacer {
 public:
  explicit FramePacer(double rate_hz) : period_s_(1.0 / rate_hz) {}

  double period_s() const { return period_s_; }

  void Wait() {
    const double now = NowSeconds();
    if (next_s_ == 0 || now > next_s_ + period_s_) {
      next_s_ = now;  // first frame, or far behind
    } else if (next_s_ > now) {
      std::this_thread::sleep_for(std::chrono::duration<double>(next_s_ - now));
    }
    next_s_ += period_s_;
  }

 private:
  double period_s_;
  double next_s_ = 0;
};

}  // namespace ostnav::server
