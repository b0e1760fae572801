#include "sim/camera/board_renderer.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace ostnav::sim {

BoardRenderer::BoardRenderer(SimCamera camera, calibration::BoardSpec board)
    : plane_(std::move(camera)), board_(std::move(board)) {
  if (board_.columns < 2 || board_.rows < 2)
    throw std::invalid_argument("BoardRenderer: a board of at least 2x2 needed");
  points_ = calibration::BoardPoints(board_);
  switch (board_.kind) {
    case calibration::BoardKind::kChessboard: {
      const double s = board_.square_mm;  // squares from -s to COLS * s, then a square of margin
      x_min_ = -2 * s;
      y_min_ = -2 * s;
      x_max_ = (board_.columns + 1) * s;
      y_max_ = (board_.rows + 1) * s;
      break;
    }
    case calibration::BoardKind::kCharuco: {
      const double s = board_.square_mm;
      x_min_ = -s;
      y_min_ = -s;
      x_max_ = (board_.columns + 1) * s;
      y_max_ = (board_.rows + 1) * s;
      markers_ = calibration::CharucoMarkers(board_);
      for (std::size_t m = 0; m < markers_.size(); ++m) {
        const Eigen::Vector3d centre = (markers_[m].corners[0] + markers_[m].corners[2]) / 2;
        marker_in_square_[{static_cast<int>(std::floor(centre.x() / s)),
                           static_cast<int>(std::floor(centre.y() / s))}] = m;
      }
      break;
    }
    case calibration::BoardKind::kAprilGrid: {
      const double reach = board_.tag_mm / 2 + board_.spacing_mm;
      const Eigen::Vector3d last =
          calibration::AprilGridTagCentre(board_, board_.columns * board_.rows - 1);
      x_min_ = -reach;
      y_min_ = -reach;
      x_max_ = last.x() + reach;
      y_max_ = last.y() + reach;
      for (int k = 0; k < board_.columns * board_.rows; ++k)
        tags_.push_back(MakeTagBitmap(board_.family, k));
      break;
    }
  }
}

double BoardRenderer::Reflectance(double x, double y) const {
  if (x < x_min_ || x > x_max_ || y < y_min_ || y > y_max_) return -1;
  switch (board_.kind) {
    case calibration::BoardKind::kChessboard: {
      const double s = board_.square_mm;
      const int i = static_cast<int>(std::floor(x / s)) + 1;  // squares 0 .. COLS across
      const int j = static_cast<int>(std::floor(y / s)) + 1;
      if (i < 0 || i > board_.columns || j < 0 || j > board_.rows) return 1;  // margin
      return (i + j) % 2 == 0 ? 0 : 1;
    }
    case calibration::BoardKind::kCharuco: {
      const double s = board_.square_mm;
      const int i = static_cast<int>(std::floor(x / s));
      const int j = static_cast<int>(std::floor(y / s));
      if (i < 0 || i >= board_.columns || j < 0 || j >= board_.rows) return 1;  // margin
      const auto it = marker_in_square_.find({i, j});
      if (it == marker_in_square_.end()) return 0;  // a black square
      const calibration::PrintedMarker& marker = markers_[it->second];
      const Eigen::Vector3d p(x, y, 0);
      const Eigen::Vector3d across = marker.corners[1] - marker.corners[0];
      const Eigen::Vector3d down = marker.corners[3] - marker.corners[0];
      const double a = (p - marker.corners[0]).dot(across) / across.squaredNorm();
      const double b = (p - marker.corners[0]).dot(down) / down.squaredNorm();
      if (a < 0 || a >= 1 || b < 0 || b >= 1) return 1;  // the white square around the marker
      const int n = marker.cells_per_side;
      return marker.cells[static_cast<int>(b * n) * n + static_cast<int>(a * n)] / 255.0;
    }
    case calibration::BoardKind::kAprilGrid: {
      const double pitch = board_.tag_mm + board_.spacing_mm;
      const int column =
          std::clamp(static_cast<int>(std::lround(x / pitch)), 0, board_.columns - 1);
      const int row = std::clamp(static_cast<int>(std::lround(y / pitch)), 0, board_.rows - 1);
      const TagBitmap& tag = tags_[row * board_.columns + column];
      const double cell = board_.tag_mm / tag.width_at_border;
      const double origin = -cell * tag.total_width / 2;
      const int c = static_cast<int>(std::floor((x - column * pitch - origin) / cell));
      const int r = static_cast<int>(std::floor((y - row * pitch - origin) / cell));
      if (c < 0 || c >= tag.total_width || r < 0 || r >= tag.total_width) return 1;
      return tag.at(c, r) / 255.0;
    }
  }
  return -1;
}

RenderedBoard BoardRenderer::Render(const Rigid3& board_to_camera,
                                    const RenderOptions& options) const {
  CheckRenderOptions(options);
  const int width = camera().width;
  const int height = camera().height;
  ReflectanceImage light(width, height, options.background_reflectance);

  RenderedBoard result;
  if (PlaneRenderer::FacesCamera(board_to_camera)) {
    // Only the pixels inside the board's outline, or every pixel when part of the board is
    // behind the camera.
    const PixelBox box = plane_.OutlineBox(board_to_camera, {x_min_, x_max_, y_min_, y_max_})
                             .value_or(plane_.Everything());
    plane_.Paint(
        board_to_camera, box, options.supersampling,
        [this](double u, double v) { return Reflectance(u, v); }, light);
    // Ground truth: the points in front of the camera whose pixel is inside the image.
    std::vector<Eigen::Vector3d> in_camera;
    std::vector<int> ids;
    for (std::size_t i = 0; i < points_.size(); ++i) {
      const Eigen::Vector3d p = board_to_camera * points_[i];
      if (p.z() <= 1e-3) continue;
      in_camera.push_back(p);
      ids.push_back(static_cast<int>(i));
    }
    const std::vector<Eigen::Vector2d> pixels = plane_.Project(in_camera);
    for (std::size_t i = 0; i < pixels.size(); ++i) {
      if (pixels[i].x() < 0 || pixels[i].y() < 0 || pixels[i].x() > width - 1 ||
          pixels[i].y() > height - 1)
        continue;
      result.point_ids.push_back(ids[i]);
      result.pixels.push_back(pixels[i]);
    }
  }
  result.image = Expose(light, options);
  return result;
}

}  // namespace ostnav::sim
