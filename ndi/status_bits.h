#pragma once
// The status words the device reports, decoded bit by bit (API Guide pp.49, 51, 94, 102, 147-149;
// shared/ref/ndi-combined-api.md §5). Each type wraps the raw bits the device sent, so nothing is
// lost, and names the bits that have a meaning.

#include <cstdint>
#include <string>

namespace ostnav::ndi {

// Per-handle port status in TX (8 hex digits) and BX (uint32) replies. A normal enabled tool
// reports 0x31; out of volume 0x71; partially out of volume 0xB1.
struct TrackingPortStatus {
  static constexpr std::uint32_t kOccupied = 1u << 0;
  static constexpr std::uint32_t kSwitch1 = 1u << 1;  // or GPIO input 1
  static constexpr std::uint32_t kSwitch2 = 1u << 2;
  static constexpr std::uint32_t kSwitch3 = 1u << 3;
  static constexpr std::uint32_t kInitialized = 1u << 4;
  static constexpr std::uint32_t kEnabled = 1u << 5;
  static constexpr std::uint32_t kOutOfVolume = 1u << 6;
  static constexpr std::uint32_t kPartiallyOutOfVolume = 1u << 7;
  static constexpr std::uint32_t kAlgorithmLimitation = 1u << 8;
  static constexpr std::uint32_t kIrInterference = 1u << 9;
  static constexpr std::uint32_t kProcessingException = 1u << 12;
  static constexpr std::uint32_t kFellBehind = 1u << 14;
  static constexpr std::uint32_t kDataBufferLimit = 1u << 15;

  std::uint32_t bits = 0;

  bool occupied() const { return bits & kOccupied; }
  bool switch_closed(int switch_1_to_3) const {
    return switch_1_to_3 >= 1 && switch_1_to_3 <= 3 && (bits & (1u << switch_1_to_3));
  }
  bool initialized() const { return bits & kInitialized; }
  bool enabled() const { return bits & kEnabled; }
  bool out_of_volume() const { return bits & kOutOfVolume; }
  bool partially_out_of_volume() const { return bits & kPartiallyOutOfVolume; }
  bool algorithm_limitation() const { return bits & kAlgorithmLimitation; }
  bool ir_interference() const { return bits & kIrInterference; }
  bool processing_exception() const { return bits & kProcessingException; }
  bool fell_behind() const { return bits & kFellBehind; }
  bool data_buffer_limit() const { return bits & kDataBufferLimit; }
  // Occupied, initialized and enabled: what PLUS requires before it trusts a transform.
  bool ready() const {
    constexpr std::uint32_t kReady = kOccupied | kInitialized | kEnabled;
    return (bits & kReady) == kReady;
  }
  friend bool operator==(TrackingPortStatus, TrackingPortStatus) = default;
};

// Port status in PHSR (3 hex digits) and PHINF option 0001 (2 hex digits).
struct SetupPortStatus {
  static constexpr std::uint32_t kOccupied = 1u << 0;
  static constexpr std::uint32_t kSwitch1 = 1u << 1;
  static constexpr std::uint32_t kSwitch2 = 1u << 2;
  static constexpr std::uint32_t kSwitch3 = 1u << 3;
  static constexpr std::uint32_t kInitialized = 1u << 4;
  static constexpr std::uint32_t kEnabled = 1u << 5;
  static constexpr std::uint32_t kFoundByCurrentSensing = 1u << 7;

  std::uint32_t bits = 0;

  bool occupied() const { return bits & kOccupied; }
  bool initialized() const { return bits & kInitialized; }
  bool enabled() const { return bits & kEnabled; }
  bool found_by_current_sensing() const { return bits & kFoundByCurrentSensing; }
  friend bool operator==(SetupPortStatus, SetupPortStatus) = default;
};

// System status at the end of TX (4 hex digits) and BX (uint16) replies. With bit 8 or 9 set the
// device withholds transforms unless reply option 0800 is used.
struct SystemStatus {
  static constexpr std::uint16_t kCommunicationSyncError = 1u << 0;
  static constexpr std::uint16_t kRecoverableProcessingException = 1u << 3;
  static constexpr std::uint16_t kPortHandleOccupied = 1u << 6;  // PLUS re-enables tools on it
  static constexpr std::uint16_t kPortHandleUnoccupied = 1u << 7;
  static constexpr std::uint16_t kDiagnosticPending = 1u << 8;  // an alert was raised/cleared
  static constexpr std::uint16_t kTemperatureOutOfRange = 1u << 9;

  std::uint16_t bits = 0;

  bool communication_sync_error() const { return bits & kCommunicationSyncError; }
  bool processing_exception() const { return bits & kRecoverableProcessingException; }
  bool port_handle_occupied() const { return bits & kPortHandleOccupied; }
  bool port_handle_unoccupied() const { return bits & kPortHandleUnoccupied; }
  bool diagnostic_pending() const { return bits & kDiagnosticPending; }
  bool temperature_out_of_range() const { return bits & kTemperatureOutOfRange; }
  friend bool operator==(SystemStatus, SystemStatus) = default;
};

// The names of the set bits, for logs: "occupied|initialized|enabled|out_of_volume".
std::string Describe(TrackingPortStatus status);
std::string Describe(SystemStatus status);

}  // namespace ostnav::ndi
