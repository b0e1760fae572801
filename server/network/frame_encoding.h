#pragma once
// One published frame as PlusServer sends it, encoded at most once per header version and then
// shared (read-only) by every client that speaks that version:
//  - TRANSFORMs: one PlusServer-style TRANSFORM per published transform, in publish order
//    (igtl/plus_transform.h), stamped with the pose's measurement time. Header version 2 carries
//    every transform with its TransformStatus metadata; header version 1 cannot say a pose is not
//    OK, so it carries only the OK ones (as PlusServer's SendValidTransformsOnly): a version-1
//    client never takes a MISSING pose for a valid one;
//  - TDATA (for clients that sent STT_TDATA): one message "TDATA_<n>Elem" holding the n
//    transforms that are OK (the protocol leaves out tools that are not visible), stamped with
//    the frame's time; header version 2 adds "<name>Status" metadata for every transform.
// Not thread-safe: the publishing thread builds it and hands out the shared bytes.

#include "server/network/send_queue.h"
#include "server/published_frame.h"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace ostnav::server {

// OpenIGTLink 32.32 Unix time of a process-clock time (core/clock.h).
std::uint64_t WireTimestamp(double process_s);

class FrameEncoding {
 public:
  explicit FrameEncoding(const PublishedFrame& frame) : frame_(frame) {}

  // header_version is igtl::kHeaderVersion1 or kHeaderVersion2.
  const SharedBytes& Transforms(std::uint16_t header_version);
  const SharedBytes& TrackingData(std::uint16_t header_version);

  // Transforms that could not be encoded (empty names, names too long for the wire), with the
  // reason; they are left out of the bytes.
  const std::vector<std::string>& problems() const { return problems_; }

 private:
  const PublishedFrame& frame_;
  std::array<SharedBytes, 2> transforms_;
  std::array<SharedBytes, 2> tracking_data_;
  std::vector<std::string> problems_;
};

}  // namespace ostnav::server
