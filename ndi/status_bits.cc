#include "ndi/status_bits.h"

#include <string_view>

namespace ostnav::ndi {
namespace {

struct BitName {
  std::uint32_t bit;
  std::string_view name;
};

template <std::size_t N>
std::string Join(std::uint32_t bits, const BitName (&names)[N]) {
  std::string text;
  std::uint32_t named = 0;
  for (const BitName& entry : names) {
    named |= entry.bit;
    if (bits & entry.bit) {
      if (!text.empty()) text.push_back('|');
      text.append(entry.name);
    }
  }
  if (bits & ~named) {
    if (!text.empty()) text.push_back('|');
    text.append("reserved");
  }
  return text.empty() ? "none" : text;
}

}  // namespace

std::string Describe(TrackingPortStatus status) {
  using S = TrackingPortStatus;
  static constexpr BitName kNames[] = {
      {S::kOccupied, "occupied"},
      {S::kSwitch1, "switch1"},
      {S::kSwitch2, "switch2"},
      {S::kSwitch3, "switch3"},
      {S::kInitialized, "initialized"},
      {S::kEnabled, "enabled"},
      {S::kOutOfVolume, "out_of_volume"},
      {S::kPartiallyOutOfVolume, "partially_out_of_volume"},
      {S::kAlgorithmLimitation, "algorithm_limitation"},
      {S::kIrInterference, "ir_interference"},
      {S::kProcessingException, "processing_exception"},
      {S::kFellBehind, "fell_behind"},
      {S::kDataBufferLimit, "data_buffer_limit"},
  };
  return Join(status.bits, kNames);
}

std::string Describe(SystemStatus status) {
  using S = SystemStatus;
  static constexpr BitName kNames[] = {
      {S::kCommunicationSyncError, "communication_sync_error"},
      {S::kRecoverableProcessingException, "processing_exception"},
      {S::kPortHandleOccupied, "port_handle_occupied"},
      {S::kPortHandleUnoccupied, "port_handle_unoccupied"},
      {S::kDiagnosticPending, "diagnostic_pending"},
      {S::kTemperatureOutOfRange, "temperature_out_of_range"},
  };
  return Join(status.bits, kNames);
}

}  // namespace ostnav::ndi
