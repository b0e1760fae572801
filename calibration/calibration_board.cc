#include "calibration/calibration_board.h"

#include "calibration/tag_corners.h"
#include "core/split.h"
#include "core/tag_layout.h"

#include <opencv2/aruco/charuco.hpp>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <map>
#include <stdexcept>

namespace ostnav::calibration {
namespace {

// A partial ChArUco or AprilTag grid view needs this many points to count.
constexpr int kMinPartialPoints = 12;
// AprilTag corners closer than this to the image border are not used (pixels).
constexpr double kBorderPx = 6;

double PositiveNumber(const std::string& board, const std::string& what, const std::string& text) {
  std::size_t used = 0;
  double value = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (text.empty() || used != text.size() || !std::isfinite(value) || !(value > 0))
    throw std::invalid_argument("--board " + board + ": " + what + " '" + text +
                                "' is not a positive number (mm)");
  return value;
}

void ParseGrid(const std::string& board, const std::string& text, BoardSpec& spec) {
  const std::vector<std::string> parts = Split(text, 'x');
  auto count = [&](const std::string& t) {
    const bool digits = !t.empty() && t.size() < 4 && std::all_of(t.begin(), t.end(), [](char c) {
      return c >= '0' && c <= '9';
    });
    return digits ? std::stoi(t) : 0;
  };
  if (parts.size() != 2 || count(parts[0]) < 2 || count(parts[1]) < 2)
    throw std::invalid_argument("--board " + board + ": '" + text +
                                "' is not COLSxROWS (two whole numbers of at least 2)");
  spec.columns = count(parts[0]);
  spec.rows = count(parts[1]);
}

const std::map<std::string, cv::aruco::PREDEFINED_DICTIONARY_NAME>& Dictionaries() {
  using namespace cv::aruco;
  static const std::map<std::string, PREDEFINED_DICTIONARY_NAME> names = {
      {"DICT_4X4_50", DICT_4X4_50},
      {"DICT_4X4_100", DICT_4X4_100},
      {"DICT_4X4_250", DICT_4X4_250},
      {"DICT_4X4_1000", DICT_4X4_1000},
      {"DICT_5X5_50", DICT_5X5_50},
      {"DICT_5X5_100", DICT_5X5_100},
      {"DICT_5X5_250", DICT_5X5_250},
      {"DICT_5X5_1000", DICT_5X5_1000},
      {"DICT_6X6_50", DICT_6X6_50},
      {"DICT_6X6_100", DICT_6X6_100},
      {"DICT_6X6_250", DICT_6X6_250},
      {"DICT_6X6_1000", DICT_6X6_1000},
      {"DICT_7X7_50", DICT_7X7_50},
      {"DICT_7X7_100", DICT_7X7_100},
      {"DICT_7X7_250", DICT_7X7_250},
      {"DICT_7X7_1000", DICT_7X7_1000},
      {"DICT_ARUCO_ORIGINAL", DICT_ARUCO_ORIGINAL},
      {"DICT_APRILTAG_16h5", DICT_APRILTAG_16h5},
      {"DICT_APRILTAG_25h9", DICT_APRILTAG_25h9},
      {"DICT_APRILTAG_36h10", DICT_APRILTAG_36h10},
      {"DICT_APRILTAG_36h11", DICT_APRILTAG_36h11}};
  return names;
}

cv::Ptr<cv::aruco::Dictionary> Dictionary(const BoardSpec& board) {
  const auto it = Dictionaries().find(board.dictionary);
  if (it == Dictionaries().end())
    throw std::invalid_argument("unknown ArUco dictionary '" + board.dictionary + "'");
  return cv::aruco::getPredefinedDictionary(it->second);
}

cv::Ptr<cv::aruco::CharucoBoard> Charuco(const BoardSpec& board) {
  return cv::aruco::CharucoBoard::create(board.columns, board.rows,
                                         static_cast<float>(board.square_mm),
                                         static_cast<float>(board.marker_mm), Dictionary(board));
}

// OpenCV's ChArUco frame (4.6) is ours: x along the columns, y down the rows, z into the board.
Eigen::Vector3d FromOpenCvCharuco(const cv::Point3f& p) {
  return {p.x, p.y, p.z};
}

cv::Mat View(const GrayImage& image) {
  return cv::Mat(image.height, image.width, CV_8UC1,
                 const_cast<std::uint8_t*>(image.pixels.data()));
}

BoardObservation NotFound(const std::string& reason) {
  BoardObservation o;
  o.reason = reason;
  return o;
}

BoardObservation DetectChessboard(const BoardSpec& board, const cv::Mat& image) {
  std::vector<cv::Point2f> corners;
  // The sector-based detector is faster and more accurate on tilted boards; the classic one
  // finds some boards it misses.
  bool found = cv::findChessboardCornersSB(image, cv::Size(board.columns, board.rows), corners,
                                           cv::CALIB_CB_NORMALIZE_IMAGE);
  if (!found)
    found = cv::findChessboardCorners(
        image, cv::Size(board.columns, board.rows), corners,
        cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK);
  if (!found)
    return NotFound("no chessboard of " + std::to_string(board.columns) + "x" +
                    std::to_string(board.rows) + " inner corners found");
  // A refinement window about a third of the smallest square seen, so it never reaches the
  // neighbouring corners.
  double smallest = 1e9;
  for (int r = 0; r < board.rows; ++r)
    for (int c = 0; c + 1 < board.columns; ++c) {
      const cv::Point2f d = corners[r * board.columns + c + 1] - corners[r * board.columns + c];
      smallest = std::min(smallest, static_cast<double>(std::hypot(d.x, d.y)));
    }
  const int half = std::clamp(static_cast<int>(smallest / 3), 2, 11);
  cv::cornerSubPix(image, corners, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 60, 1e-4));
  // A board with an odd COLS + ROWS is not symmetric under a half turn: the square diagonally
  // outside corner 0 is black (square (0, 0)), outside the last corner white. The detectors may
  // start from either end; start from corner 0.
  if ((board.columns + board.rows) % 2 == 1) {
    const cv::Point2f c0 = corners[0];
    const cv::Point2f across = corners[1] - c0;
    const cv::Point2f down = corners[board.columns] - c0;
    auto grey = [&](cv::Point2f p) {
      const int x = std::clamp(static_cast<int>(std::lround(p.x)), 0, image.cols - 1);
      const int y = std::clamp(static_cast<int>(std::lround(p.y)), 0, image.rows - 1);
      return static_cast<int>(image.at<std::uint8_t>(y, x));
    };
    const int outside = grey(c0 - 0.5f * (across + down));  // square (0, 0): black
    const int beside = grey(c0 + 0.5f * (across - down));   // square (1, 0): white
    if (outside > beside) std::reverse(corners.begin(), corners.end());
  }
  BoardObservation o;
  o.found = true;
  for (std::size_t i = 0; i < corners.size(); ++i) {
    o.point_ids.push_back(static_cast<int>(i));
    o.pixels.emplace_back(corners[i].x, corners[i].y);
  }
  return o;
}

BoardObservation DetectCharuco(const BoardSpec& board, const cv::Mat& image) {
  const cv::Ptr<cv::aruco::CharucoBoard> charuco = Charuco(board);
  std::vector<std::vector<cv::Point2f>> marker_corners;
  std::vector<int> marker_ids;
  cv::Ptr<cv::aruco::DetectorParameters> parameters = cv::aruco::DetectorParameters::create();
  cv::aruco::detectMarkers(image, charuco->dictionary, marker_corners, marker_ids, parameters);
  if (marker_ids.empty()) return NotFound("no ArUco marker of " + board.dictionary + " found");
  std::vector<cv::Point2f> corners;
  std::vector<int> ids;
  cv::aruco::interpolateCornersCharuco(marker_corners, marker_ids, image, charuco, corners, ids);
  if (static_cast<int>(ids.size()) < kMinPartialPoints)
    return NotFound("only " + std::to_string(ids.size()) + " ChArUco corners found (" +
                    std::to_string(marker_ids.size()) + " markers); at least " +
                    std::to_string(kMinPartialPoints) + " needed");
  // Refine again in a window that stays inside the white margin around the markers (their edges
  // would pull a larger window): the scale from the markers' own sides.
  double side_px = 0;
  for (const std::vector<cv::Point2f>& marker : marker_corners)
    for (int k = 0; k < 4; ++k) {
      const cv::Point2f d = marker[(k + 1) % 4] - marker[k];
      side_px += std::hypot(d.x, d.y) / (4.0 * static_cast<double>(marker_corners.size()));
    }
  const double margin_px = side_px / board.marker_mm * (board.square_mm - board.marker_mm) / 2;
  const int half = std::clamp(static_cast<int>(margin_px * 0.8), 2, 11);
  cv::cornerSubPix(image, corners, cv::Size(half, half), cv::Size(-1, -1),
                   cv::TermCriteria(cv::TermCriteria::EPS | cv::TermCriteria::COUNT, 60, 1e-4));
  BoardObservation o;
  o.found = true;
  for (std::size_t i = 0; i < ids.size(); ++i) {
    o.point_ids.push_back(ids[i]);
    o.pixels.emplace_back(corners[i].x, corners[i].y);
  }
  return o;
}

BoardObservation DetectAprilGrid(const BoardSpec& board, const GrayImage& image) {
  const int tag_count = board.columns * board.rows;
  BoardObservation o;
  std::vector<bool> seen(tag_count, false);
  for (const DetectedTag& tag :
       DetectTagCorners(image.pixels.data(), image.width, image.height, board.family)) {
    if (tag.id >= tag_count || seen[tag.id]) continue;  // not on this board, or seen twice
    // The library refines a tag's edges from the pixels on both sides: a tag touching the image
    // border has lost one side and its corners move by pixels.
    bool near_border = false;
    for (const Eigen::Vector2d& c : tag.corners_px)
      near_border = near_border || c.x() < kBorderPx || c.y() < kBorderPx ||
                    c.x() > image.width - 1 - kBorderPx || c.y() > image.height - 1 - kBorderPx;
    if (near_border) continue;
    seen[tag.id] = true;
    for (int k = 0; k < 4; ++k) {
      o.point_ids.push_back(4 * tag.id + k);
      o.pixels.push_back(tag.corners_px[k]);
    }
  }
  if (static_cast<int>(o.point_ids.size()) < kMinPartialPoints)
    return NotFound("only " + std::to_string(o.point_ids.size() / 4) + " tags of the " +
                    std::to_string(board.columns) + "x" + std::to_string(board.rows) + " " +
                    board.family + " grid found; at least " +
                    std::to_string(kMinPartialPoints / 4) + " needed");
  o.found = true;
  return o;
}

}  // namespace

BoardSpec ParseBoardSpec(const std::string& text) {
  const std::vector<std::string> parts = Split(text, ':');
  BoardSpec spec;
  const std::string& kind = parts[0];
  if (kind == "chessboard") {
    if (parts.size() != 3)
      throw std::invalid_argument("--board " + text + ": expected chessboard:COLSxROWS:SQUARE_MM");
    spec.kind = BoardKind::kChessboard;
    ParseGrid(text, parts[1], spec);
    spec.square_mm = PositiveNumber(text, "SQUARE_MM", parts[2]);
    if (spec.columns == spec.rows)
      throw std::invalid_argument(
          "--board " + text +
          ": a chessboard with as many inner corners across as down can be read turned by 90 "
          "degrees; use one with different counts (such as 9x6)");
  } else if (kind == "charuco") {
    if (parts.size() != 4 && parts.size() != 5)
      throw std::invalid_argument("--board " + text +
                                  ": expected charuco:COLSxROWS:SQUARE_MM:MARKER_MM[:DICT]");
    spec.kind = BoardKind::kCharuco;
    ParseGrid(text, parts[1], spec);
    spec.square_mm = PositiveNumber(text, "SQUARE_MM", parts[2]);
    spec.marker_mm = PositiveNumber(text, "MARKER_MM", parts[3]);
    if (parts.size() == 5) spec.dictionary = parts[4];
    if (Dictionaries().count(spec.dictionary) == 0)
      throw std::invalid_argument("--board " + text + ": unknown ArUco dictionary '" +
                                  spec.dictionary + "' (OpenCV's names, such as DICT_5X5_100)");
    if (!(spec.marker_mm < spec.square_mm))
      throw std::invalid_argument("--board " + text + ": the marker must be smaller than a square");
    const int markers = (spec.columns * spec.rows) / 2;
    if (markers > Dictionary(spec)->bytesList.rows)
      throw std::invalid_argument("--board " + text + ": " + std::to_string(markers) +
                                  " markers needed but " + spec.dictionary + " has only " +
                                  std::to_string(Dictionary(spec)->bytesList.rows));
  } else if (kind == "aprilgrid") {
    if (parts.size() != 4)
      throw std::invalid_argument("--board " + text +
                                  ": expected aprilgrid:COLSxROWS:TAG_MM:SPACING_MM");
    spec.kind = BoardKind::kAprilGrid;
    ParseGrid(text, parts[1], spec);
    spec.tag_mm = PositiveNumber(text, "TAG_MM", parts[2]);
    spec.spacing_mm = PositiveNumber(text, "SPACING_MM", parts[3]);
    // Each tag needs its white ring of one cell (a tag36h11 cell is an eighth of the tag).
    if (spec.spacing_mm < spec.tag_mm / 8)
      throw std::invalid_argument("--board " + text +
                                  ": SPACING_MM must be at least an eighth of TAG_MM (the white "
                                  "ring each tag needs)");
    if (spec.columns * spec.rows > 587)
      throw std::invalid_argument("--board " + text + ": tag36h11 has only 587 tags");
  } else {
    throw std::invalid_argument("--board " + text + ": unknown board kind '" + kind +
                                "' (chessboard, charuco or aprilgrid)");
  }
  return spec;
}

std::string ToString(const BoardSpec& board) {
  const std::string grid = std::to_string(board.columns) + "x" + std::to_string(board.rows);
  auto mm = [](double v) {
    std::string s = std::to_string(v);
    while (!s.empty() && s.back() == '0') s.pop_back();
    if (!s.empty() && s.back() == '.') s.pop_back();
    return s;
  };
  switch (board.kind) {
    case BoardKind::kChessboard:
      return "chessboard:" + grid + ":" + mm(board.square_mm);
    case BoardKind::kCharuco:
      return "charuco:" + grid + ":" + mm(board.square_mm) + ":" + mm(board.marker_mm) + ":" +
             board.dictionary;
    case BoardKind::kAprilGrid:
      return "aprilgrid:" + grid + ":" + mm(board.tag_mm) + ":" + mm(board.spacing_mm);
  }
  return "?";
}

std::vector<Eigen::Vector3d> BoardPoints(const BoardSpec& board) {
  std::vector<Eigen::Vector3d> points;
  switch (board.kind) {
    case BoardKind::kChessboard:
      for (int r = 0; r < board.rows; ++r)
        for (int c = 0; c < board.columns; ++c)
          points.emplace_back(c * board.square_mm, r * board.square_mm, 0);
      break;
    case BoardKind::kCharuco: {
      const cv::Ptr<cv::aruco::CharucoBoard> charuco = Charuco(board);  // outlives the loop
      for (const cv::Point3f& p : charuco->chessboardCorners)
        points.push_back(FromOpenCvCharuco(p));
      break;
    }
    case BoardKind::kAprilGrid:
      for (int k = 0; k < board.columns * board.rows; ++k)
        for (const Eigen::Vector3d& corner : TagCornersInTag(board.tag_mm))
          points.push_back(AprilGridTagCentre(board, k) + corner);
      break;
  }
  return points;
}

std::vector<PrintedMarker> CharucoMarkers(const BoardSpec& board) {
  if (board.kind != BoardKind::kCharuco) throw std::invalid_argument("not a ChArUco board");
  const cv::Ptr<cv::aruco::CharucoBoard> charuco = Charuco(board);
  const int bits = charuco->dictionary->markerSize;
  std::vector<PrintedMarker> markers;
  for (std::size_t m = 0; m < charuco->ids.size(); ++m) {
    PrintedMarker marker;
    marker.id = charuco->ids[m];
    for (int k = 0; k < 4; ++k) {
      marker.corners[k] = FromOpenCvCharuco(charuco->objPoints[m][k]);
    }
    const cv::Mat code = cv::aruco::Dictionary::getBitsFromByteList(
        charuco->dictionary->bytesList.row(marker.id), bits);
    marker.cells_per_side = bits + 2;
    marker.cells.assign(static_cast<std::size_t>(marker.cells_per_side) * marker.cells_per_side, 0);
    for (int r = 0; r < bits; ++r)
      for (int c = 0; c < bits; ++c)
        marker.cells[(r + 1) * marker.cells_per_side + c + 1] =
            code.at<std::uint8_t>(r, c) ? 255 : 0;
    markers.push_back(std::move(marker));
  }
  return markers;
}

Eigen::Vector3d AprilGridTagCentre(const BoardSpec& board, int index) {
  const double pitch = board.tag_mm + board.spacing_mm;
  return {(index % board.columns) * pitch, (index / board.columns) * pitch, 0};
}

GrayImage ReadGrayImage(const std::filesystem::path& path) {
  const cv::Mat image = cv::imread(path.string(), cv::IMREAD_GRAYSCALE);
  if (image.empty()) throw std::runtime_error(path.string() + ": cannot be read as an image");
  GrayImage result;
  result.width = image.cols;
  result.height = image.rows;
  result.pixels.resize(static_cast<std::size_t>(image.cols) * image.rows);
  for (int y = 0; y < image.rows; ++y)
    std::copy(image.ptr<std::uint8_t>(y), image.ptr<std::uint8_t>(y) + image.cols,
              result.pixels.begin() + static_cast<std::ptrdiff_t>(y) * image.cols);
  return result;
}

std::vector<std::filesystem::path> ImageFilesIn(const std::filesystem::path& folder) {
  std::error_code ec;
  if (!std::filesystem::is_directory(folder, ec))
    throw std::runtime_error(folder.string() + ": is not a folder");
  std::vector<std::filesystem::path> files;
  for (const auto& entry : std::filesystem::directory_iterator(folder)) {
    if (!entry.is_regular_file()) continue;
    std::string extension = entry.path().extension().string();
    std::transform(extension.begin(), extension.end(), extension.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    static const std::vector<std::string> known = {".png", ".jpg",  ".jpeg", ".bmp",
                                                   ".tif", ".tiff", ".pgm",  ".ppm"};
    if (std::find(known.begin(), known.end(), extension) != known.end())
      files.push_back(entry.path());
  }
  std::sort(files.begin(), files.end());
  return files;
}

BoardObservation DetectBoard(const BoardSpec& board, const GrayImage& image) {
  if (image.width <= 0 || image.height <= 0 ||
      image.pixels.size() != static_cast<std::size_t>(image.width) * image.height)
    return NotFound("empty image");
  switch (board.kind) {
    case BoardKind::kChessboard:
      return DetectChessboard(board, View(image));
    case BoardKind::kCharuco:
      return DetectCharuco(board, View(image));
    case BoardKind::kAprilGrid:
      return DetectAprilGrid(board, image);
  }
  return NotFound("unknown board kind");
}

}  // namespace ostnav::calibration
