#include "server/devices/camera/tag_detector.h"

#include <apriltag/apriltag.h>
#include <apriltag/tag16h5.h>
#include <apriltag/tag25h9.h>
#include <apriltag/tag36h11.h>
#include <apriltag/tagStandard41h12.h>

#include <algorithm>
#include <map>
#include <stdexcept>

namespace ostnav::server {

// The library's pixel-centre convention minus OpenCV's.
constexpr double kLibraryPixelOffset = 0.5;

struct TagDetector::Library {
  apriltag_family_t* family = nullptr;
  void (*destroy_family)(apriltag_family_t*) = nullptr;
  apriltag_detector_t* detector = nullptr;

  ~Library() {
    if (detector) apriltag_detector_destroy(detector);
    if (family) destroy_family(family);
  }
};

TagDetector::TagDetector(const TagDetectorOptions& options)
    : options_(options), library_(std::make_unique<Library>()) {
  if (!(options.decimation >= 1.0) || options.decimation > 8)
    throw std::invalid_argument("tag detector: decimation must be in [1, 8]");
  if (!(options.sigma >= 0)) throw std::invalid_argument("tag detector: sigma must be >= 0");
  if (options.threads < 1 || options.threads > 64)
    throw std::invalid_argument("tag detector: threads must be 1..64");
  if (options.max_hamming < 0 || options.max_hamming > 2)
    throw std::invalid_argument("tag detector: max_hamming must be 0..2");
  const std::string& f = options.family;
  if (f == "tag36h11") {
    library_->family = tag36h11_create();
    library_->destroy_family = tag36h11_destroy;
  } else if (f == "tag25h9") {
    library_->family = tag25h9_create();
    library_->destroy_family = tag25h9_destroy;
  } else if (f == "tag16h5") {
    library_->family = tag16h5_create();
    library_->destroy_family = tag16h5_destroy;
  } else if (f == "tagStandard41h12") {
    library_->family = tagStandard41h12_create();
    library_->destroy_family = tagStandard41h12_destroy;
  } else {
    throw std::invalid_argument("tag detector: unknown family '" + f +
                                "' (known: tag36h11, tag25h9, tag16h5, tagStandard41h12)");
  }
  library_->detector = apriltag_detector_create();
  apriltag_detector_add_family_bits(library_->detector, library_->family, options.max_hamming);
  library_->detector->quad_decimate = static_cast<float>(options.decimation);
  library_->detector->quad_sigma = static_cast<float>(options.sigma);
  library_->detector->refine_edges = options.refine_edges;
  library_->detector->decode_sharpening = options.decode_sharpening;
  library_->detector->nthreads = options.threads;
}

TagDetector::~TagDetector() = default;

namespace {

void CheckView(const GrayImageView& image) {
  if (image.data == nullptr || image.width <= 0 || image.height <= 0 || image.stride < image.width)
    throw std::invalid_argument("tag detector: empty image or stride smaller than width");
}

}  // namespace

std::vector<TagDetection> TagDetector::DetectInRegions(const GrayImageView& image,
                                                       const std::vector<PixelRegion>& regions) {
  CheckView(image);
  std::map<int, TagDetection> by_id;
  std::vector<TagDetection> result;
  for (const PixelRegion& region : regions) {
    const int x0 = std::clamp(region.x, 0, image.width);
    const int y0 = std::clamp(region.y, 0, image.height);
    const int x1 = std::clamp(region.x + region.width, 0, image.width);
    const int y1 = std::clamp(region.y + region.height, 0, image.height);
    if (x1 - x0 < 16 || y1 - y0 < 16) continue;  // too small to hold a tag
    // The library reads the pixels and never writes them; it takes a non-const pointer.
    image_u8_t view{x1 - x0, y1 - y0, image.stride,
                    const_cast<std::uint8_t*>(image.data) +
                        static_cast<std::ptrdiff_t>(y0) * image.stride + x0};
    zarray_t* detections = apriltag_detector_detect(library_->detector, &view);
    for (int i = 0; i < zarray_size(detections); ++i) {
      apriltag_detection_t* d = nullptr;
      zarray_get(detections, i, &d);
      if (d->hamming > options_.max_hamming) continue;
      TagDetection tag;
      tag.id = d->id;
      tag.hamming = d->hamming;
      tag.decision_margin = d->decision_margin;
      for (int k = 0; k < 4; ++k)
        tag.corners_px[k] = Eigen::Vector2d(d->p[k][0] + x0 - kLibraryPixelOffset,
                                            d->p[k][1] + y0 - kLibraryPixelOffset);
      tag.centre_px =
          Eigen::Vector2d(d->c[0] + x0 - kLibraryPixelOffset, d->c[1] + y0 - kLibraryPixelOffset);
      if (regions.size() == 1) {
        result.push_back(tag);
      } else {
        // Overlapping regions see the same tag twice: keep the better decode.
        auto [it, inserted] = by_id.emplace(tag.id, tag);
        if (!inserted && tag.decision_margin > it->second.decision_margin) it->second = tag;
      }
    }
    apriltag_detections_destroy(detections);
  }
  if (regions.size() != 1)
    for (const auto& [id, tag] : by_id) result.push_back(tag);
  return result;
}

std::vector<TagDetection> TagDetector::Detect(const GrayImageView& image) {
  return DetectInRegions(image, {PixelRegion{0, 0, image.width, image.height}});
}

}  // namespace ostnav::server
