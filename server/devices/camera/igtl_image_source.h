#pragma once
// Frames streamed as OpenIGTLink IMAGE messages (igtl/image_message.h) by a sender this source
// connects to: the virtual operating room's simulated cameras, or any PLUS/Slicer peer. Only
// 8-bit grey images whose DEVICE_NAME is device_name are taken; others are skipped (and
// logged once per kind).
//
// Time: the message's timestamp is Unix time (32.32); it is mapped to the process clock
// (core/clock.h). A timestamp of 0, or one later than the arrival, is replaced by the arrival
// time, so a sender's clock running ahead never makes a pose look fresher than it is. When the
// sender is faster than the camera thread, the frames already arrived are skipped to the newest
// (counted as dropped), so a slow consumer never falls behind.
//
// A sender that is not there yet, or goes away, is survived: the source says so in Status() and
// connects again on its ReconnectSchedule; after max_attempts failures in a row it gives up and
// Finished() becomes true.

#include "server/devices/camera/camera_device.h"
#include "server/devices/camera/reconnect_schedule.h"

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <string>

namespace ostnav::igtl {
class Connection;
struct Message;
}  // namespace ostnav::igtl

namespace ostnav::server {

struct IgtlImageSourceOptions {
  std::string host = "127.0.0.1";
  int port = 18950;
  std::string device_name;  // empty: take any device's images
  double connect_timeout_s = 1.0;
  double receive_timeout_s = 0.1;  // Next() returns nullopt after this without a frame
  ReconnectOptions reconnect;
};

class IgtlImageSource : public CameraFrameSource {
 public:
  // Does not connect yet: the first Next() does.
  explicit IgtlImageSource(IgtlImageSourceOptions options);
  ~IgtlImageSource() override;

  std::optional<CameraImage> Next() override;
  bool Finished() const override;
  std::string Status() const override;

  std::uint64_t frames() const { return frames_; }
  std::uint64_t dropped() const { return dropped_; }  // skipped for a newer one
  std::uint64_t connections() const { return connections_; }

 private:
  void SetStatus(std::string status);
  void Disconnected(const std::string& reason);
  // The image in `message` if it is one for this camera; logs why not otherwise.
  std::optional<CameraImage> Take(const igtl::Message& message);

  IgtlImageSourceOptions options_;
  std::unique_ptr<igtl::Connection> connection_;
  ReconnectSchedule schedule_;
  double last_timestamp_s_ = -1e300;
  bool warned_other_ = false;
  bool warned_late_ = false;
  mutable std::mutex mutex_;
  std::string status_;
  bool gave_up_ = false;
  std::atomic<std::uint64_t> frames_{0};
  std::atomic<std::uint64_t> dropped_{0};
  std::atomic<std::uint64_t> connections_{0};
};

}  // namespace ostnav::server
