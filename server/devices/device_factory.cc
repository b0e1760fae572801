#include "server/devices/device_factory.h"

#include "server/devices/camera/igtl_image_source.h"
#include "server/devices/camera/image_folder_source.h"
#include "server/devices/camera/v4l2_source.h"
#include "server/devices/camera/video_file_source.h"
#include "server/devices/replay/replay_device.h"

#include <stdexcept>

namespace ostnav::server {
namespace {

std::unique_ptr<Device> MakeCameraDevice(const DeviceConfig& config, const DeviceOptions& options) {
  const CameraDeviceConfig& camera = *config.camera;
  CameraDeviceOptions device;
  device.name = config.name;
  device.camera_frame = camera.camera_frame;
  device.intrinsics = LoadCameraIntrinsics(camera.intrinsics);  // ConfigError names the file
  device.detector.family = camera.detector.family;
  device.detector.decimation = camera.detector.decimate;
  device.detector.sigma = camera.detector.sigma;
  device.detector.refine_edges = camera.detector.refine_edges;
  device.pose.tag.sigma_px = camera.pixel_noise_px;
  device.bodies = camera.layouts;
  device.frame_rate_hz = camera.frame_rate_hz;
  device.validity_s = camera.validity_s.value_or(0.0);
  device.roi.enabled = camera.roi.enabled;
  device.roi.full_frame_every = camera.roi.full_frame_every;
  device.roi.margin_px = camera.roi.margin_px;
  device.roi.search_decimation = camera.roi.search_decimation;
  return std::make_unique<CameraDevice>(device, MakeCameraFrameSource(config, options));
}

}  // namespace

std::unique_ptr<CameraFrameSource> MakeCameraFrameSource(const DeviceConfig& config,
                                                         const DeviceOptions& options) {
  if (!config.camera) throw std::invalid_argument("device \"" + config.name + "\" is no camera");
  const CameraSourceConfig& source = config.camera->source;
  switch (source.type) {
    case CameraSourceType::kV4l2:
      return std::make_unique<V4l2Source>(V4l2SourceOptions{source.v4l2->device, source.v4l2->width,
                                                            source.v4l2->height, source.v4l2->fps,
                                                            options.camera_reconnect});
    case CameraSourceType::kVideo:
      return std::make_unique<VideoFileSource>(VideoFileSourceOptions{
          source.video->file, source.video->loop, config.camera->frame_rate_hz});
    case CameraSourceType::kFolder:
      return std::make_unique<ImageFolderSource>(ImageFolderSourceOptions{
          source.folder->folder, source.folder->rate_hz, source.folder->loop});
    case CameraSourceType::kIgtl: {
      IgtlImageSourceOptions igtl;
      igtl.host = source.igtl->host;
      igtl.port = source.igtl->port;
      igtl.device_name = source.igtl->device_name;
      igtl.reconnect = options.camera_reconnect;
      return std::make_unique<IgtlImageSource>(igtl);
    }
  }
  throw std::invalid_argument("device \"" + config.name + "\": unknown camera source type");
}

std::unique_ptr<Device> MakeDevice(const DeviceConfig& config, const DeviceSetConfig& set,
                                   const DeviceOptions& options) {
  switch (config.type) {
    case DeviceType::kNdi:
      return std::make_unique<NdiDevice>(config, set, options.ndi);
    case DeviceType::kReplay:
      return MakeReplayDevice(config);
    case DeviceType::kCamera:
      return MakeCameraDevice(config, options);
  }
  throw std::invalid_argument("device \"" + config.name + "\": unknown device type");
}

}  // namespace ostnav::server
