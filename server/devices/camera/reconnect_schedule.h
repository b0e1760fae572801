#pragma once
// When a camera source that lost its camera (or never had it) tries again: the first retry after
// first_delay_s, each further one after twice the delay up to max_delay_s, and after max_attempts
// failures in a row the source gives up (its Finished() becomes true and Health says so). A
// connection that worked and was lost starts the count again.

#include "core/clock.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <thread>

namespace ostnav::server {

struct ReconnectOptions {
  double first_delay_s = 0.5;
  double max_delay_s = 5.0;
  int max_attempts = 30;  // failed attempts in a row before giving up
};

class ReconnectSchedule {
 public:
  explicit ReconnectSchedule(ReconnectOptions options = {}) : options_(options) {}

  // Whether an attempt may be made now (the first one always may).
  bool Due(double now_s) const { return !GaveUp() && now_s >= next_s_; }
  bool GaveUp() const { return failures_ >= options_.max_attempts; }
  int failures() const { return failures_; }
  int max_attempts() const { return options_.max_attempts; }
  // Seconds until the next attempt (0 when due).
  double DelayFrom(double now_s) const { return std::max(0.0, next_s_ - now_s); }

  void Failed(double now_s) {
    ++failures_;
    const double delay = options_.first_delay_s * std::pow(2.0, std::min(failures_ - 1, 20));
    next_s_ = now_s + std::min(delay, options_.max_delay_s);
  }
  void Succeeded() {
    failures_ = 0;
    next_s_ = 0;
  }
  // A working connection went away: retry after the first delay, with a fresh count.
  void Lost(double now_s) {
    failures_ = 0;
    next_s_ = now_s + options_.first_delay_s;
  }

  // Sleeps until the next attempt is due, but at most max_wait_s (a source's Next must return
  // within about a frame period).
  void WaitForNext(double max_wait_s) const {
    const double wait = std::min(DelayFrom(NowSeconds()), max_wait_s);
    if (wait > 0) std::this_thread::sleep_for(std::chrono::duration<double>(wait));
  }

 private:
  ReconnectOptions options_;
  int failures_ = 0;
  double next_s_ = 0;
};

}  // namespace ostnav::server
