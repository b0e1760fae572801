// ostnav-tags: detects AprilTags in an image and prints each tag's corners and pose, for setting
// up and checking a camera; measures a camera's corner noise (pixel_noise_px) from its images.
//
//   ostnav-tags detect IMAGE --fx F --fy F --cx F --cy F --tag-size-mm S [--json]
//   ostnav-tags detect IMAGE --intrinsics camera.json --tag-size-mm S [--json]
//   ostnav-tags noise --images DIR --intrinsics camera.json (--layout L.json | --tag-size-mm S)

#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>

#include "core/config_reader.h"
#include "core/rigid_transform.h"
#include "core/tag_layout.h"
#include "server/devices/camera/body_pose.h"
#include "server/devices/camera/camera_intrinsics.h"
#include "server/devices/camera/image_folder_source.h"
#include "server/devices/camera/pixel_noise_estimator.h"
#include "server/devices/camera/tag_detector.h"
#include "server/devices/camera/tag_pose.h"

namespace {

using namespace ostnav;
using namespace ostnav::server;

constexpr const char* kUsage = R"(usage: ostnav-tags detect IMAGE --tag-size-mm S
           (--fx F --fy F --cx F --cy F [--distortion k1,k2,p1,p2[,k3...]] | --intrinsics FILE)
           [--family tag36h11] [--decimation 2] [--sigma 0] [--no-refine-edges]
           [--sigma-px 0.1] [--json]
       ostnav-tags noise --images DIR (--layout L.json [--layout ...] | --tag-size-mm S)
           (--fx F --fy F --cx F --cy F [--distortion ...] | --intrinsics FILE)
           [--family tag36h11] [--decimation 2] [--sigma 0] [--no-refine-edges] [--json]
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

noise measures the camera's corner noise, the "pixel_noise_px" of its device config (the pose
covariance's calibrated pixel noise), from the images in DIR without any ground truth: from the
residual reprojection error of every pose fit, with 2N - 6 degrees of freedom for N corners.
Take 20 or more images of a tag body (--layout, the tag layout file the server uses; several
bodies may be given) or of single tags of one size (--tag-size-mm), at the distances and angles
of use; bodies of several tags measure faster (26 degrees of freedom per view of four tags, 2 per
single tag). It prints the estimate with its 95 % confidence interval and the config line.
Ambiguous single-tag poses are left out. Exit 0 measured, 1 images unreadable or too few fits
(it says how many degrees of freedom it has and needs), 2 wrong command line.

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

// The camera's intrinsics from --intrinsics FILE or from --fx/--fy/--cx/--cy/--distortion.
struct IntrinsicsArgs {
  std::optional<std::string> path;
  std::optional<double> fx, fy, cx, cy;
  std::vector<double> distortion;

  // Takes the flag at args[i] (and its value) if it is one of these; false if it is not.
  bool Take(const std::vector<std::string>& args, std::size_t& i) {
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
    else if (a == "--distortion")
      distortion = ParseList(a, value());
    else if (a == "--intrinsics")
      path = value();
    else
      return false;
    return true;
  }

  // Exits 2 for a wrong combination, 1 for an unreadable calibration file.
  CameraIntrinsics Load() const {
    CameraIntrinsics intrinsics;
    if (path) {
      if (fx || fy || cx || cy || !distortion.empty())
        UsageError("give either --intrinsics or --fx/--fy/--cx/--cy/--distortion, not both");
      try {
        return LoadCameraIntrinsics(*path);
      } catch (const ConfigError& e) {
        std::cerr << "ostnav-tags: " << e.what() << "\n";
        std::exit(1);
      }
    }
    if (!fx || !fy || !cx || !cy) UsageError("--fx, --fy, --cx and --cy are all needed");
    if (!(*fx > 0) || !(*fy > 0)) UsageError("--fx and --fy must be positive");
    intrinsics.fx = *fx;
    intrinsics.fy = *fy;
    intrinsics.cx = *cx;
    intrinsics.cy = *cy;
    intrinsics.distortion = distortion;
    return intrinsics;
  }
};

int Detect(const std::vector<std::string>& args) {
  std::optional<std::string> image_path;
  std::optional<double> tag_size;
  IntrinsicsArgs camera;
  TagDetectorOptions detector_options;
  TagPoseOptions pose_options;
  bool json = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) UsageError(a + " needs a value");
      return args[++i];
    };
    if (camera.Take(args, i))
      continue;
    else if (a == "--tag-size-mm")
      tag_size = ParseNumber(a, value());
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

  const CameraIntrinsics intrinsics = camera.Load();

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

int Noise(const std::vector<std::string>& args) {
  std::optional<std::string> folder;
  std::optional<double> tag_size;
  std::vector<std::string> layout_paths;
  IntrinsicsArgs camera;
  TagDetectorOptions detector_options;
  bool json = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string& a = args[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= args.size()) UsageError(a + " needs a value");
      return args[++i];
    };
    if (camera.Take(args, i))
      continue;
    else if (a == "--images")
      folder = value();
    else if (a == "--layout")
      layout_paths.push_back(value());
    else if (a == "--tag-size-mm")
      tag_size = ParseNumber(a, value());
    else if (a == "--family")
      detector_options.family = value();
    else if (a == "--decimation")
      detector_options.decimation = ParseNumber(a, value());
    else if (a == "--sigma")
      detector_options.sigma = ParseNumber(a, value());
    else if (a == "--no-refine-edges")
      detector_options.refine_edges = false;
    else if (a == "--json")
      json = true;
    else
      UsageError("unknown option " + a);
  }
  if (!folder) UsageError("noise needs --images DIR");
  if (layout_paths.empty() == !tag_size)
    UsageError("give either --layout (one or more) or --tag-size-mm, not both nor neither");
  if (tag_size && !(*tag_size > 0)) UsageError("--tag-size-mm must be positive");
  const CameraIntrinsics intrinsics = camera.Load();

  std::vector<TagLayout> layouts;
  try {
    for (const std::string& path : layout_paths) layouts.push_back(LoadTagLayout(path));
  } catch (const ConfigError& e) {
    std::cerr << "ostnav-tags: " << e.what() << "\n";
    return 1;
  }
  std::vector<std::filesystem::path> files;
  try {
    files = ImageFolderSource({.folder = *folder}).files();
  } catch (const CameraSourceError& e) {
    std::cerr << "ostnav-tags: " << e.what() << "\n";
    return 1;
  }
  std::unique_ptr<TagDetector> detector;
  try {
    detector = std::make_unique<TagDetector>(detector_options);
  } catch (const std::invalid_argument& e) {
    UsageError(e.what());
  }

  PixelNoiseEstimator estimator;
  nlohmann::ordered_json per_image = nlohmann::json::array();
  int unreadable = 0;
  for (const std::filesystem::path& file : files) {
    const cv::Mat image = cv::imread(file.string(), cv::IMREAD_GRAYSCALE);
    if (image.empty()) {
      std::cerr << "ostnav-tags: " << file.string() << ": cannot read the image (skipped)\n";
      ++unreadable;
      continue;
    }
    const std::vector<TagDetection> tags =
        detector->Detect({image.data, image.cols, image.rows, static_cast<int>(image.step)});
    // Each detected tag a body of its own when no layout is given.
    std::vector<TagLayout> bodies = layouts;
    if (layouts.empty()) {
      for (const TagDetection& tag : tags) {
        TagLayout alone;
        alone.body = "Tag";
        alone.family = detector_options.family;
        alone.tags.push_back({tag.id, *tag_size, Rigid3::Identity()});
        bodies.push_back(alone);
      }
    }
    int fits = 0;
    for (const TagLayout& body : bodies) {
      const std::optional<BodyPose> pose = EstimateBodyPose(body, tags, intrinsics);
      if (!pose || pose->ambiguous) continue;
      estimator.AddBodyPose(*pose);
      ++fits;
    }
    per_image.push_back(
        {{"image", file.filename().string()}, {"tags", tags.size()}, {"fits", fits}});
  }

  const PixelNoiseEstimate estimate = estimator.Estimate();
  nlohmann::ordered_json out;
  out["images"] = files.size() - unreadable;
  out["unreadable_images"] = unreadable;
  out["fits"] = estimate.fits;
  out["degrees_of_freedom"] = estimate.degrees_of_freedom;
  out["usable"] = estimate.usable;
  out["pixel_noise_px"] = estimate.sigma_px;
  out["confidence_95_px"] = {estimate.low_px, estimate.high_px};
  out["per_image"] = per_image;
  if (json) {
    std::cout << out.dump(2) << "\n";
  } else {
    std::cout << *folder << ": " << files.size() - unreadable << " images, corner noise "
              << DescribePixelNoise(estimate) << "\n";
    if (estimate.usable) {
      char line[64];
      std::snprintf(line, sizeof line, "\"pixel_noise_px\": %.3f", estimate.sigma_px);
      std::cout << "for the camera's device config: " << line << "\n";
    }
  }
  if (!estimate.usable) {
    std::cerr << "ostnav-tags: too few pose fits to measure the corner noise: "
              << estimate.degrees_of_freedom << " degrees of freedom, "
              << PixelNoiseEstimator::kMinDegreesOfFreedom
              << " needed (more images, or a body of several tags)\n";
    return 1;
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
  if (args[0] == "noise") return Noise({args.begin() + 1, args.end()});
  UsageError("unknown command '" + args[0] + "'");
}
