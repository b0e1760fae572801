#pragma once
// Camera calibration boards: what `ostnav-calibrate camera --board ...` accepts, where each of a
// board's points lies on it, and finding those points in an image.
//
//   chessboard:COLSxROWS:SQUARE_MM                 COLSxROWS inner corners (OpenCV's pattern size)
//   charuco:COLSxROWS:SQUARE_MM:MARKER_MM[:DICT]   COLSxROWS squares; DICT an OpenCV predefined
//                                                  dictionary (default DICT_5X5_100)
//   aprilgrid:COLSxROWS:TAG_MM:SPACING_MM          COLSxROWS AprilTags (tag36h11, ids 0, 1, ...
//                                                  row by row); TAG_MM the black square's edge,
//                                                  SPACING_MM the gap between neighbouring tags
//
// Board frame (mm): x along the columns, y along the rows, z = x cross y, into the board (the
// printed side faces a camera that sees z pointing away from it, as for tags).
//  - chessboard: origin at inner corner 0; corner (c, r) at (c, r) * SQUARE_MM, id r * COLS + c.
//  - charuco: OpenCV's CharucoBoard (aruco contrib 4.6, whose frame is this one): corner id k
//    at its chessboardCorners[k]; square (0, 0) is black.
//  - aprilgrid: tag k (column k % COLS, row k / COLS) centred at (column, row) * (TAG + SPACING);
//    point id 4 k + i is the tag's corner i in the library's order (core/tag_layout.h).
// Pixel convention: OpenCV's, the centre of the top-left pixel is (0, 0).

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace ostnav::calibration {

enum class BoardKind { kChessboard, kCharuco, kAprilGrid };

struct BoardSpec {
  BoardKind kind = BoardKind::kChessboard;
  int columns = 0;  // inner corners (chessboard), squares (charuco) or tags (aprilgrid) across
  int rows = 0;
  double square_mm = 0;                     // chessboard, charuco
  double marker_mm = 0;                     // charuco: the ArUco marker's edge
  std::string dictionary = "DICT_5X5_100";  // charuco
  double tag_mm = 0;                        // aprilgrid: the black border square's edge
  double spacing_mm = 0;                    // aprilgrid: the gap between neighbouring tags
  std::string family = "tag36h11";          // aprilgrid
};

// Parses the --board text above. Throws std::invalid_argument saying what is wrong.
BoardSpec ParseBoardSpec(const std::string& text);
std::string ToString(const BoardSpec& board);

// Every point of the board in the board frame (mm), indexed by point id.
std::vector<Eigen::Vector3d> BoardPoints(const BoardSpec& board);

// One printed ArUco marker of a ChArUco board, for rendering and printing it.
struct PrintedMarker {
  int id = 0;
  // Corners of the marker's black square in the board frame: the top-left, top-right,
  // bottom-right and bottom-left of the marker's bitmap.
  std::array<Eigen::Vector3d, 4> corners;
  int cells_per_side = 0;           // the bitmap with its one-cell black border
  std::vector<std::uint8_t> cells;  // row-major, 0 black, 255 white
};
std::vector<PrintedMarker> CharucoMarkers(const BoardSpec& board);

// Centre of aprilgrid tag `index` (its id) in the board frame.
Eigen::Vector3d AprilGridTagCentre(const BoardSpec& board, int index);

// 8-bit grey image, row-major.
struct GrayImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;
};
// Reads any image OpenCV can (png, jpg, pgm, ...) as grey. Throws std::runtime_error naming the
// file when it cannot.
GrayImage ReadGrayImage(const std::filesystem::path& path);
// The image files of a folder (png, jpg, jpeg, bmp, tif, tiff, pgm, ppm), sorted by name.
std::vector<std::filesystem::path> ImageFilesIn(const std::filesystem::path& folder);

// The board points found in one image.
struct BoardObservation {
  bool found = false;
  std::string reason;  // why not, when not found
  std::vector<int> point_ids;
  std::vector<Eigen::Vector2d> pixels;  // refined to sub-pixel
};

// Finds the board: a chessboard must show every inner corner; a ChArUco or AprilTag grid board
// at least 12 of its points (so partial views near the image edges count).
BoardObservation DetectBoard(const BoardSpec& board, const GrayImage& image);

}  // namespace ostnav::calibration
