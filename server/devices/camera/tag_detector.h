#pragma once
// AprilTag detection with the apriltag library (libapriltag 3.3), one detector per camera thread:
// a TagDetector owns its detector and its own family instance (the library's families must not be
// shared between detectors) and is not thread-safe; make one per thread.
//
//   TagDetector detector({.family = "tag36h11", .decimation = 2});
//   for (const TagDetection& tag : detector.Detect(image)) ... tag.id, tag.corners_px ...
//
// Corners come in the library's order (counter-clockwise around the tag, starting at the tag
// frame's (-s/2, +s/2) corner) but in OpenCV's pixel convention: the library puts the centre of the
// top-left pixel at (0.5, 0.5), OpenCV at (0, 0), so 0.5 px is subtracted here, once (measured:
// corner RMS 0.06 px instead of 0.71 px against exact ground truth, see
// tests/server/camera_detection_test.cc). The corners are still distorted pixels.

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace ostnav::server {

// 8-bit grey image in memory owned by the caller, rows `stride` bytes apart.
struct GrayImageView {
  const std::uint8_t* data = nullptr;
  int width = 0;
  int height = 0;
  int stride = 0;
};

// A rectangle of pixels [x, x + width) x [y, y + height).
struct PixelRegion {
  int x = 0, y = 0, width = 0, height = 0;
};

struct TagDetectorOptions {
  std::string family = "tag36h11";  // tag36h11, tag25h9, tag16h5, tagStandard41h12
  double decimation = 2.0;          // quad search on a decimated image; decoding stays full-size
  double sigma = 0.0;               // Gaussian blur before the quad search (0.8 for noisy images)
  bool refine_edges = true;         // essential for accurate corners
  double decode_sharpening = 0.25;
  int threads = 1;
  int max_hamming = 1;  // accept detections with at most this many corrected bits (the library: 2)
};

struct TagDetection {
  int id = 0;
  int hamming = 0;
  double decision_margin = 0;
  std::array<Eigen::Vector2d, 4> corners_px;  // library order, OpenCV convention, distorted
  Eigen::Vector2d centre_px = Eigen::Vector2d::Zero();
};

class TagDetector {
 public:
  // Throws std::invalid_argument for an unknown family or options out of range.
  explicit TagDetector(const TagDetectorOptions& options = {});
  ~TagDetector();
  TagDetector(const TagDetector&) = delete;
  TagDetector& operator=(const TagDetector&) = delete;

  const TagDetectorOptions& options() const { return options_; }

  // Every tag of the family found in the image. Throws std::invalid_argument for an empty view.
  std::vector<TagDetection> Detect(const GrayImageView& image);

  // Searches only `regions` (clipped to the image; no copy of the pixels) and returns the tags
  // found there in full-image pixels. An id found in two overlapping regions is reported once.
  std::vector<TagDetection> DetectInRegions(const GrayImageView& image,
                                            const std::vector<PixelRegion>& regions);

 private:
  struct Library;  // the apriltag detector and family (tag_detector.cc)
  TagDetectorOptions options_;
  std::unique_ptr<Library> library_;
};

}  // namespace ostnav::server
