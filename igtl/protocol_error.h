#pragma once
// An OpenIGTLink message (or a value to be sent as one) that breaks the protocol: a field that
// does not fit, a size that does not add up, a checksum that does not match. The message says
// what is wrong and where (message type, device name, byte offset) so a log line is enough to
// find the sender's mistake.

#include <stdexcept>

namespace ostnav::igtl {

class ProtocolError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// The body's CRC64 differs from the header's. The message's size was consistent, so a stream can
// skip it and stay in step with the sender.
class CrcMismatch : public ProtocolError {
 public:
  using ProtocolError::ProtocolError;
};

}  // namespace ostnav::igtl
