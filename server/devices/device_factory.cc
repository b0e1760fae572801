#include "server/devices/device_factory.h"

#include "server/devices/replay/replay_device.h"

#include <stdexcept>

namespace ostnav::server {

std::unique_ptr<Device> MakeDevice(const DeviceConfig& config, const DeviceSetConfig& set,
                                   const DeviceOptions& options) {
  switch (config.type) {
    case DeviceType::kNdi:
      return std::make_unique<NdiDevice>(config, set, options.ndi);
    case DeviceType::kReplay:
      return MakeReplayDevice(config);
  }
  throw std::invalid_argument("device \"" + config.name + "\": unknown device type");
}

}  // namespace ostnav::server
