#pragma once
// Device frame number -> host time, with the jitter of the host's receive times filtered out.
//
// A reply reaches the host some variable time after the tracker measured it (serial buffering,
// USB polling, thread scheduling). The tracker's frame counter, in contrast, ticks at a steady
// rate. Like PLUS's timestamp filtering, FrameClock fits host receive time as a straight line of
// frame number over the last kWindow frames (least squares) and reads the frame's time off the
// line: the jitter averages out, the clock offset and any drift between the clocks are kept.
//
//   FrameClock clock;
//   double measured_s = clock.Add(record.frame_number, NowSeconds());
#include <cstddef>
#include <cstdint>
#include <deque>

namespace ostnav::server {

class FrameClock {
 public:
  static constexpr std::size_t kWindow = 20;

  // Adds one received frame and returns its filtered host time (s, process clock). With fewer
  // than three frames in the window, or all of them with the same frame number, the receive time
  // is returned as is. A frame number that goes backwards (the device was reset: power-up, break,
  // RESET, TSTART 80) starts the fit again.
  double Add(std::uint32_t frame_number, double host_receive_s);

  // Forgets every frame (call after a reconnect).
  void Reset() { samples_.clear(); }

  std::size_t size() const { return samples_.size(); }

 private:
  struct Sample {
    std::uint32_t frame_number;
    double host_s;
  };
  std::deque<Sample> samples_;
};

}  // namespace ostnav::server
