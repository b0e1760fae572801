#include "server/devices/camera/igtl_image_source.h"

#include "core/byte_stream.h"
#include "core/clock.h"
#include "core/logging.h"
#include "igtl/connection.h"
#include "igtl/image_message.h"
#include "igtl/protocol_error.h"

#include <sstream>

namespace ostnav::server {

IgtlImageSource::IgtlImageSource(IgtlImageSourceOptions options)
    : options_(std::move(options)), schedule_(options_.reconnect) {
  SetStatus("not connected yet to " + options_.host + ":" + std::to_string(options_.port));
}

IgtlImageSource::~IgtlImageSource() = default;

void IgtlImageSource::SetStatus(std::string status) {
  std::lock_guard<std::mutex> lock(mutex_);
  status_ = std::move(status);
}

std::string IgtlImageSource::Status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  std::ostringstream text;
  text << status_ << " (" << frames_ << " frames, " << dropped_ << " skipped for newer ones)";
  return text.str();
}

bool IgtlImageSource::Finished() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return gave_up_;
}

void IgtlImageSource::Disconnected(const std::string& reason) {
  connection_.reset();
  schedule_.Lost(NowSeconds());
  OSTNAV_LOG_WARNING("camera source: " << reason << "; reconnecting");
  SetStatus(reason + "; reconnecting");
}

std::optional<CameraImage> IgtlImageSource::Take(const igtl::Message& message) {
  if (message.type != igtl::kImageType) return std::nullopt;  // STATUS, TRANSFORM...: not ours
  if (!options_.device_name.empty() && message.device_name != options_.device_name) {
    if (!warned_other_) {
      OSTNAV_LOG_INFO("camera source: skipping IMAGE messages of device '"
                      << message.device_name << "' (this camera takes '" << options_.device_name
                      << "')");
      warned_other_ = true;
    }
    return std::nullopt;
  }
  igtl::GreyImage grey = igtl::ReadImageMessage(message);  // throws ProtocolError
  const double arrival = NowSeconds();
  double time = arrival;
  if (message.timestamp != 0) {
    time = std::min(arrival, ProcessSecondsFromUnixSeconds(FromIgtlTimestamp(message.timestamp)));
    if (arrival - time > 1.0 && !warned_late_) {
      OSTNAV_LOG_WARNING("camera source: frames arrive " << arrival - time
                                                         << " s after their timestamps");
      warned_late_ = true;
    }
  }
  if (time <= last_timestamp_s_) return std::nullopt;  // not newer than the last: skip
  last_timestamp_s_ = time;
  CameraImage image;
  image.width = grey.width;
  image.height = grey.height;
  image.pixels = std::move(grey.pixels);
  image.timestamp_s = time;
  return image;
}

std::optional<CameraImage> IgtlImageSource::Next() {
  if (!connection_) {
    if (Finished()) return std::nullopt;
    if (!schedule_.Due(NowSeconds())) {
      schedule_.WaitForNext(options_.receive_timeout_s);
      return std::nullopt;
    }
    try {
      connection_ = std::make_unique<igtl::Connection>(
          igtl::Connection::Connect(options_.host, options_.port, options_.connect_timeout_s));
    } catch (const std::exception& e) {
      const double now = NowSeconds();
      schedule_.Failed(now);
      const int n = schedule_.failures();
      std::ostringstream text;
      text << "cannot connect to the image sender: " << e.what();
      if (schedule_.GaveUp()) {
        text << "; gave up after " << n << " attempts";
        std::lock_guard<std::mutex> lock(mutex_);
        gave_up_ = true;
      } else {
        text << "; retry in " << schedule_.DelayFrom(now) << " s (attempt " << n + 1 << " of "
             << schedule_.max_attempts() << ")";
      }
      if (n <= 3 || n % 10 == 0 || schedule_.GaveUp())
        OSTNAV_LOG_WARNING("camera source: " << text.str());
      SetStatus(text.str());
      return std::nullopt;
    }
    schedule_.Succeeded();
    ++connections_;
    OSTNAV_LOG_INFO("camera source: connected to " << connection_->peer());
    SetStatus("receiving from " + connection_->peer());
  }
  try {
    std::optional<CameraImage> newest;
    // Wait for one message, then take every one already there: the newest frame wins.
    double timeout = options_.receive_timeout_s;
    while (std::optional<igtl::Message> message = connection_->Receive(timeout)) {
      timeout = 0;
      try {
        std::optional<CameraImage> image = Take(*message);
        if (!image) continue;
        if (newest) ++dropped_;
        newest = std::move(image);
      } catch (const igtl::ProtocolError& e) {
        // A well-framed IMAGE we cannot use (colour, 16 bits): skip it, keep the connection.
        OSTNAV_LOG_WARNING("camera source: IMAGE skipped: " << e.what());
      }
    }
    if (newest) ++frames_;
    return newest;
  } catch (const ConnectionClosed&) {
    Disconnected("the image sender " + connection_->peer() + " went away");
  } catch (const igtl::ProtocolError& e) {
    Disconnected("the image sender sent bytes that are not OpenIGTLink (" + std::string(e.what()) +
                 ")");
  } catch (const IoError& e) {
    Disconnected(std::string("the connection to the image sender failed: ") + e.what());
  }
  return std::nullopt;
}

}  // namespace ostnav::server
