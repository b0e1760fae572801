// ostnav-tags: detects AprilTags in an image and prints each tag's corners and pose, for setting
// up and checking a camera.
//
//   ostnav-tags detect IMAGE --fx F --fy F --cx F --cy F --tag-size-mm S [--json]
//   ostnav-tags detect IMAGE --intrinsics camera.json --tag-size-mm S [--json]

#include <cstdlib>
#include <iostream>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/config_reader.h"
#include "core/rigid_transform.h"
#include "server/devices/camera/camera_intrinsics.h"
#include "server/devices/camera/tag_detector.h"
#include "server/devices/camera/tag_pose.h"

namespace {

using namespace ostnav;
using namespace ostnav::server;

constexpr const char* kUsage = R"(usage: ostnav-tags detect IMAGE --tag-size-mm S
           (--fx F --fy F --cx F --cy F [--distortion k1,k2,p1,p2[,k3...]] | --intrinsics FILE)
           [--family tag36h11] [--decimation 2] [--sigma 0] [--no-refine-edges]
           [--sigma-px 0.1] [--json]
       ostnav-tags --help

Detects AprilTags in IMAGE (any format OpenCV reads; colour is converted to grey) and prints, per
tag, its id, its corners in pixels and its pose (TagToCamera, mm): IPPE-square with both
solutions kept and the flip resolved by the reprojection-error ratio; a tag whose flip cannot be
resolved is printed with "pose_choice": "ambiguous" and must not be trusted.

  --tag-size-mm S    edge of the tag's black square (mm); all tags are taken to be this size
  --fx .. --cy       pinhole intrinsics in pixels (OpenCV convention: top-left pixel centre 0,0)
  --distortion       OpenCV distortion coefficients, comma-separated
  --intrinsics FILE  a camera calibration JSON (fx, fy, cx, cy, distortion, rms_px, per_image_px)
  --family           tag36h11 (default), tag25h9, tag16h5, tagStandard41h12
  --decimation D     quad search on a D-times smaller image (default 2)
  --sigma S          Gaussian blur before the quad search (default 0; 0.8 for noisy images)
  --sigma-px P       corner noise for the pose covariance (default 0.1 px)
  --json             {"tags": [{"id", "corners_px": 4 x [u, v] in the library's order,
                     "translation_mm", "quaternion_wxyz", "reprojection_px", ...}]}

Corners are in the library's order (counter-clockwise, starting at the tag frame's (-s/2, +s/2)
corner) and OpenCV's pixel convention (the library's +0.5 px offset removed).
Exit codes: 0 done (also when no tag is found), 1 image or calibration unreadable, 2 wrong
command line.
)";

[[noreturn]] void UsageError(const std::string& message) {
  std::cerr << "ostnav-tags: " << message << "\n(ostnav-tags --help for usage)\n";
  std::exit(2);
}

double ParseNumber(const std::string& flag, const std::string& text) {
  std::size_t used = 0;
  double value = 0;
  try {
    value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != text.size() || !std::isfinite(value))
    UsageError(flag + " expects a number, got '" + text + "'");
  return value;
}

std::vector<double> ParseList(const std::string& flag, const std::string& text) {
  std::vector<double> values;
  std::stringstream stream(text);
  std::string item;
  while (std::getline(stream, item, ',')) values.push_back(ParseNumber(flag, item));
  return values;
}

const char* ChoiceName(TagPoseChoice choice) {
  switch (choice) {
    case TagPoseChoice::kByPreviousPose:
      return "previous_pose";
    case TagPoseChoice::kByErrorRatio:
      return "error_ratio";
    case TagPoseChoice::kAmbiguous:
      return "ambiguous";
  }
  return "?";
}

int Detect(const std::vector<std::string>& args) {
  std::optional<std::string> image_path, intrinsics_path;
  std::optional<double> fx, fy, cx, cy, tag_size;
  std::vector<double> distortion;
  TagDetectorOptions detector_options;
  TagPoseOptions pose_options;
  bool json = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) UsageError(a + " needs a value");
      return args[++i];
    };
    if (a == "--fx")
      fx = ParseNumber(a, value());
    else if (a == "--fy")
      fy = ParseNumber(a, value());
    else if (a == "--cx")
      cx = ParseNumber(a, value());
    else if (a == "--cy")
      cy = ParseNumber(a, value());
    else if (a == "--tag-size-mm")
      tag_size = ParseNumber(a, value());
    else if (a == "--distortion")
      distortion = ParseList(a, value());
    else if (a == "--intrinsics")
      intrinsics_path = value();
    else if (a == "--family")
      detector_options.family = value();
    else if (a == "--decimation")
      detector_options.decimation = ParseNumber(a, value());
    else if (a == "--sigma")
      detector_options.sigma = ParseNumber(a, value());
    else if (a == "--sigma-px")
      pose_options.sigma_px = ParseNumber(a, value());
    else if (a == "--no-refine-edges")
      detector_options.refine_edges = false;
    else if (a == "--json")
      json = true;
    else if (!a.empty() && a[0] == '-')
      UsageError("unknown option " + a);
    else if (!image_path)
      image_path = a;
    else
      UsageError("more than one image given");
  }
  if (!image_path) UsageError("detect needs an IMAGE");
  if (!tag_size || !(*tag_size > 0)) UsageError("--tag-size-mm must be given and positive");

  CameraIntrinsics intrinsics;
  if (intrinsics_path) {
    if (fx || fy || cx || cy || !distortion.empty())
      UsageError("give either --intrinsics or --fx/--fy/--cx/--cy/--distortion, not both");
    try {
      intrinsics = LoadCameraIntrinsics(*intrinsics_path);
    } catch (const ConfigError& e) {
      std::cerr << "ostnav-tags: " << e.what() << "\n";
      return 1;
    }
  } else {
    if (!fx || !fy || !cx || !cy) UsageError("--fx, --fy, --cx and --cy are all needed");
    if (!(*fx > 0) || !(*fy > 0)) UsageError("--fx and --fy must be positive");
    intrinsics.fx = *fx;
    intrinsics.fy = *fy;
    intrinsics.cx = *cx;
    intrinsics.cy = *cy;
    intrinsics.distortion = distortion;
  }

  const cv::Mat image = cv::imread(*image_path, cv::IMREAD_GRAYSCALE);
  if (image.empty()) {
    std::cerr << "ostnav-tags: " << *image_path << ": cannot read the image\n";
    return 1;
  }
  std::vector<TagDetection> tags;
  try {
    TagDetector detector(detector_options);
    tags = detector.Detect({image.data, image.cols, image.rows, static_cast<int>(image.step)});
  } catch (const std::invalid_argument& e) {
    UsageError(e.what());
  }

  nlohmann::ordered_json out;
  out["image"] = *image_path;
  out["width"] = image.cols;
  out["height"] = image.rows;
  out["tags"] = nlohmann::json::array();
  for (const TagDetection& tag : tags) {
    const std::vector<Eigen::Vector2d> distorted(tag.corners_px.begin(), tag.corners_px.end());
    const std::vector<Eigen::Vector2d> ideal = UndistortPixels(intrinsics, distorted);
    const TagPose pose = EstimateTagPose({ideal[0], ideal[1], ideal[2], ideal[3]}, *tag_size,
                                         intrinsics, pose_options);
    const NdiPose q = ToNdi(pose.best.tag_to_camera);
    nlohmann::ordered_json entry;
    entry["id"] = tag.id;
    entry["hamming"] = tag.hamming;
    entry["decision_margin"] = tag.decision_margin;
    entry["corners_px"] = nlohmann::json::array();
    for (const Eigen::Vector2d& c : tag.corners_px) entry["corners_px"].push_back({c.x(), c.y()});
    entry["translation_mm"] = {q[4], q[5], q[6]};
    entry["quaternion_wxyz"] = {q[0], q[1], q[2], q[3]};
    entry["reprojection_px"] = pose.best.reprojection_px;
    entry["pose_choice"] = ChoiceName(pose.choice);
    entry["error_ratio"] = std::isfinite(pose.error_ratio) ? nlohmann::json(pose.error_ratio)
                                                           : nlohmann::json(nullptr);
    std::vector<double> sd;
    for (int k = 0; k < 6; ++k) sd.push_back(std::sqrt(pose.covariance(k, k)));
    entry["rotation_sd_deg"] = {DegreesFromRadians(sd[0]), DegreesFromRadians(sd[1]),
                                DegreesFromRadians(sd[2])};
    entry["translation_sd_mm"] = {sd[3], sd[4], sd[5]};
    out["tags"].push_back(entry);
  }
  if (json) {
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  std::cout << *image_path << ": " << image.cols << "x" << image.rows << ", " << tags.size()
            << " tag(s) of " << detector_options.family << "\n";
  for (const auto& entry : out["tags"]) {
    std::cout << "  id " << entry["id"] << ": at " << entry["translation_mm"].dump() << " mm, q "
              << entry["quaternion_wxyz"].dump() << ", reprojection " << entry["reprojection_px"]
              << " px, " << entry["pose_choice"].get<std::string>() << "\n";
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty()) UsageError("no command");
  if (args[0] == "--help" || args[0] == "-h") {
    std::cout << kUsage;
    return 0;
  }
  if (args[0] == "detect") return Detect({args.begin() + 1, args.end()});
  UsageError("unknown command '" + args[0] + "'");
}
