#include "calibration/tag_corners.h"

#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagStandard41h12.h>

#include <memory>
#include <stdexcept>

namespace ostnav::calibration {
namespace {

// The library's pixel-centre convention minus OpenCV's.
constexpr double kLibraryPixelOffset = 0.5;

struct Family {
  apriltag_family_t* family = nullptr;
  void (*destroy)(apriltag_family_t*) = nullptr;
  ~Family() {
    if (family) destroy(family);
  }
};

void Create(const std::string& name, Family& f) {
  if (name == "tag36h11") {
    f.family = tag36h11_create();
    f.destroy = tag36h11_destroy;
  } else if (name == "tag25h9") {
    f.family = tag25h9_create();
    f.destroy = tag25h9_destroy;
  } else if (name == "tag16h5") {
    f.family = tag16h5_create();
    f.destroy = tag16h5_destroy;
  } else if (name == "tagStandard41h12") {
    f.family = tagStandard41h12_create();
    f.destroy = tagStandard41h12_destroy;
  } else {
    throw std::invalid_argument("unknown AprilTag family '" + name +
                                "' (known: tag36h11, tag25h9, tag16h5, tagStandard41h12)");
  }
}

}  // namespace

std::vector<DetectedTag> DetectTagCorners(const std::uint8_t* pixels, int width, int height,
                                          const std::string& family, double decimation) {
  if (pixels == nullptr || width <= 0 || height <= 0)
    throw std::invalid_argument("tag detection: empty image");
  if (!(decimation >= 1.0) || decimation > 8)
    throw std::invalid_argument("tag detection: decimation must be in [1, 8]");
  Family f;
  Create(family, f);
  std::unique_ptr<apriltag_detector_t, void (*)(apriltag_detector_t*)> detector(
      apriltag_detector_create(), apriltag_detector_destroy);
  apriltag_detector_add_family_bits(detector.get(), f.family, 1);
  detector->quad_decimate = static_cast<float>(decimation);
  detector->quad_sigma = 0;
  detector->refine_edges = true;
  detector->nthreads = 1;
  // The library reads the pixels and never writes them; it takes a non-const pointer.
  image_u8_t view{width, height, width, const_cast<std::uint8_t*>(pixels)};
  zarray_t* detections = apriltag_detector_detect(detector.get(), &view);
  std::vector<DetectedTag> result;
  for (int i = 0; i < zarray_size(detections); ++i) {
    apriltag_detection_t* d = nullptr;
    zarray_get(detections, i, &d);
    if (d->hamming > 0) continue;
    DetectedTag tag;
    tag.id = d->id;
    tag.decision_margin = d->decision_margin;
    for (int k = 0; k < 4; ++k)
      tag.corners_px[k] =
          Eigen::Vector2d(d->p[k][0] - kLibraryPixelOffset, d->p[k][1] - kLibraryPixelOffset);
    result.push_back(tag);
  }
  apriltag_detections_destroy(detections);
  return result;
}

}  // namespace ostnav::calibration
