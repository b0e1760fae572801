#pragma once
// Renders what a camera sees of a camera calibration board (calibration/calibration_board.h: a
// chessboard, a ChArUco board or an AprilTag grid): the flat printed board, seen through the
// camera's pinhole model and lens distortion (each pixel's ray meets the board plane through the
// plane's homography: sim/camera/plane_renderer.h, as for tags), anti-aliased by supersampling,
// then blurred, exposed and made noisy. The ground truth, every board point's pixel, comes with it.
//
//   BoardRenderer renderer(MakeHdWebcam(), ParseBoardSpec("chessboard:9x6:25"));
//   const RenderedBoard view = renderer.Render(board_to_camera, options);
//
// The board carries a white margin around its pattern (a square for chessboards and ChArUco
// boards, the tag spacing for AprilTag grids). RenderOptions' occluders and white_margin_cells
// are not used here.

#include "calibration/calibration_board.h"
#include "core/rigid_transform.h"
#include "sim/camera/plane_renderer.h"
#include "sim/camera/sim_camera.h"
#include "sim/camera/tag_bitmap.h"
#include "sim/camera/tag_renderer.h"

#include <Eigen/Core>

#include <map>
#include <vector>

namespace ostnav::sim {

struct RenderedBoard {
  GrayImage image;
  // The board points whose true pixel (with distortion) lies inside the image, and that pixel.
  std::vector<int> point_ids;
  std::vector<Eigen::Vector2d> pixels;
};

class BoardRenderer {
 public:
  // Throws std::invalid_argument for a camera or board that cannot be rendered.
  BoardRenderer(SimCamera camera, calibration::BoardSpec board);

  const SimCamera& camera() const { return plane_.camera(); }
  const calibration::BoardSpec& board() const { return board_; }

  // The printed side faces the camera when the board's z axis points away from it; seen from
  // behind, the image shows only the background.
  RenderedBoard Render(const Rigid3& board_to_camera, const RenderOptions& options) const;

  // Reflectance (0 black, 1 white) of the printed board at board point (x, y) mm; negative off
  // the board.
  double Reflectance(double x_mm, double y_mm) const;

 private:
  PlaneRenderer plane_;  // the camera's rays; paints the board
  calibration::BoardSpec board_;
  std::vector<Eigen::Vector3d> points_;
  double x_min_ = 0, x_max_ = 0, y_min_ = 0, y_max_ = 0;         // the board's extent, mm
  std::vector<TagBitmap> tags_;                                  // aprilgrid, by id
  std::vector<calibration::PrintedMarker> markers_;              // charuco
  std::map<std::pair<int, int>, std::size_t> marker_in_square_;  // charuco (column, row) -> marker
};

}  // namespace ostnav::sim
