#include "hmd_client/snapshot.h"

#include <opencv2/imgcodecs.hpp>

#include <system_error>

namespace ostnav::hmd {

void WriteSnapshot(const cv::Mat& side_by_side, int eye_width, const std::filesystem::path& dir) {
  if (side_by_side.cols != 2 * eye_width) {
    throw SnapshotError("snapshot: the image is " + std::to_string(side_by_side.cols) +
                        " pixels wide, not two eyes of " + std::to_string(eye_width));
  }
  std::error_code error;
  std::filesystem::create_directories(dir, error);
  if (error) {
    throw SnapshotError("snapshot: cannot create " + dir.string() + ": " + error.message());
  }
  const cv::Rect left(0, 0, eye_width, side_by_side.rows);
  const cv::Rect right(eye_width, 0, eye_width, side_by_side.rows);
  for (const auto& [name, image] :
       {std::pair{"left.png", side_by_side(left)}, std::pair{"right.png", side_by_side(right)},
        std::pair{"side_by_side.png", side_by_side}}) {
    const std::filesystem::path file = dir / name;
    bool written = false;
    try {
      written = cv::imwrite(file.string(), image);
    } catch (const cv::Exception& e) {
      throw SnapshotError("snapshot: cannot write " + file.string() + ": " + e.what());
    }
    if (!written) throw SnapshotError("snapshot: cannot write " + file.string());
  }
}

}  // namespace ostnav::hmd
