#pragma once
// Makes the Device a device-set entry describes: an NDI tracker (server/devices/ndi/ndi_device.h),
// the replay of a sequence file (server/devices/replay/replay_device.h), or an AprilTag camera
// (server/devices/camera/camera_device.h) with its frame source (V4L2, video file, image folder
// or OpenIGTLink IMAGE stream).
//
//   for (const DeviceConfig& config : set.devices) devices.push_back(MakeDevice(config, set));

#include "core/device_set_config.h"
#include "server/devices/camera/camera_device.h"
#include "server/devices/camera/reconnect_schedule.h"
#include "server/devices/device.h"
#include "server/devices/ndi/ndi_device.h"

#include <memory>

namespace ostnav::server {

// Knobs of the devices that the config does not hold (tests shorten the NDI timeouts).
struct DeviceOptions {
  NdiDeviceOptions ndi;
  ReconnectOptions camera_reconnect;  // V4L2 cameras and OpenIGTLink image senders
};

// Throws what the device's constructor throws (a tool definition or recording that cannot be
// read, an NDI device without tools, camera intrinsics that cannot be read, a video or image
// folder that cannot be used), each naming the device and the reason. A V4L2 camera or an
// image sender that is not there is not an error here: the device starts and retries.
std::unique_ptr<Device> MakeDevice(const DeviceConfig& config, const DeviceSetConfig& set,
                                   const DeviceOptions& options = {});

// The frame source a camera entry names (the camera case of MakeDevice).
std::unique_ptr<CameraFrameSource> MakeCameraFrameSource(const DeviceConfig& config,
                                                         const DeviceOptions& options = {});

}  // namespace ostnav::server
