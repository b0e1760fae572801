#pragma once
// Device frame number -> host time, with the jitter of the host's receive times filtered out.
//
// A reply reaches the host some time after the tracker measured it: the wait for the next poll
// (the driver polls a little faster than the device measures, so up to one poll period), serial
// buffering, USB polling, thread scheduling. Every one of these delays is positive. The
// tracker's frame counter, in contrast, ticks at a steady rate. FrameClock fits host receive time
// as a straight line of frame number over the last kWindow frames (least squares: the slope, i.e.
// the device's frame period in host seconds, drift included), then lowers the line onto the
// earliest receive in the window: the frame's time is read off that lower envelope. PLUS's
// timestamp filtering keeps the least-squares line itself, which dates every frame by the mean
// delay (about half a poll period, 21 ms at 20 Hz): late enough to misalign a moving tool with a
// camera stamped at exposure. The delay that is left is the smallest one in the window (the
// transfer of the reply itself and a few ms of poll phase).
//   FrameClock clock;
//   double measured_s = clock.Add(record.frame_number, NowSeconds());
#include <cstddef>
#include <cstdint>
#include <deque>

namespace ostnav::server {

class FrameClock {
 public:
  // 5 s at 20 Hz: enough frames for a slope good to a few microseconds per frame, and for one
  // of them to have arrived with (nearly) no wait.
  static constexpr std::size_t kWindow = 100;

  // Adds one received frame and returns its filtered host time (s, process clock). With fewer
  // than three frames in the window, or all of them with the same frame number, the receive time
  // is returned as is. A frame number that goes backwards (the device was reset: power-up, break,
  // RESET, TSTART 80) starts the fit again.
  double Add(std::uint32_t frame_number, double host_receive_s);

  // Forgets every frame (call after a reconnect).
  void Reset() {
    samples_.clear();
    have_last_date_ = false;
  }

  std::size_t size() const { return samples_.size(); }

 private:
  struct Sample {
    std::uint32_t frame_number;
    double host_s;
  };
  static constexpr double kMinAdvance = 0.9;  // of the frame step, between consecutive dates
  double Remember(std::uint32_t frame_number, double date_s);

  std::deque<Sample> samples_;
  bool have_last_date_ = false;
  std::uint32_t last_frame_ = 0;
  double last_date_s_ = 0;
};

}  // namespace ostnav::server
