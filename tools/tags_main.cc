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
#include "tools/cli/options.h"

namespace {

using namespace ostnav;
using namespace ostnav::server;
namespace cli = ostnav::cli;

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

[[noreturn]] void RefuseCommandLine(const std::string& message) {
  std::cerr << "ostnav-tags: " << message << "\n(ostnav-tags --help for usage)\n";
  std::exit(2);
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

// The camera's intrinsics: --intrinsics FILE or --fx/--fy/--cx/--cy/--distortion.
void DeclareIntrinsics(cli::OptionSet& options) {
  options.Value("--fx", "F", "focal length in x (px)")
      .Value("--fy", "F", "focal length in y (px)")
      .Value("--cx", "F", "principal point x (px)")
      .Value("--cy", "F", "principal point y (px)")
      .Value("--distortion", "k1,k2,p1,p2[,k3...]", "OpenCV distortion coefficients")
      .Value("--intrinsics", "FILE", "a camera calibration JSON instead of --fx .. --distortion");
}

// Exits 2 for a wrong combination, 1 for an unreadable calibration file.
CameraIntrinsics LoadIntrinsics(const cli::ParsedOptions& parsed) {
  const std::optional<double> fx = parsed.Number("--fx"), fy = parsed.Number("--fy"),
                              cx = parsed.Number("--cx"), cy = parsed.Number("--cy");
  std::vector<double> distortion;
  if (const auto text = parsed.Get("--distortion"))
    distortion = cli::ParseNumbers("--distortion", *text);
  if (const auto path = parsed.Get("--intrinsics")) {
    if (fx || fy || cx || cy || !distortion.empty())
      RefuseCommandLine("give either --intrinsics or --fx/--fy/--cx/--cy/--distortion, not both");
    try {
      return LoadCameraIntrinsics(*path);
    } catch (const ConfigError& e) {
      std::cerr << "ostnav-tags: " << e.what() << "\n";
      std::exit(1);
    }
  }
  if (!fx || !fy || !cx || !cy) RefuseCommandLine("--fx, --fy, --cx and --cy are all needed");
  if (!(*fx > 0) || !(*fy > 0)) RefuseCommandLine("--fx and --fy must be positive");
  CameraIntrinsics intrinsics;
  intrinsics.fx = *fx;
  intrinsics.fy = *fy;
  intrinsics.cx = *cx;
  intrinsics.cy = *cy;
  intrinsics.distortion = distortion;
  return intrinsics;
}

// The AprilTag detector's options, shared by detect and noise.
void DeclareDetector(cli::OptionSet& options) {
  options.Value("--family", "NAME", "tag36h11 (default), tag25h9, tag16h5, tagStandard41h12")
      .Value("--decimation", "D", "quad search on a D-times smaller image (default 2)")
      .Value("--sigma", "S", "Gaussian blur before the quad search (default 0)")
      .Flag("--no-refine-edges", "do not refine the quads' edges");
}

TagDetectorOptions DetectorOptions(const cli::ParsedOptions& parsed) {
  TagDetectorOptions options;
  options.family = parsed.Get("--family", options.family);
  options.decimation = parsed.Number("--decimation", options.decimation);
  options.sigma = parsed.Number("--sigma", options.sigma);
  options.refine_edges = !parsed.Flag("--no-refine-edges");
  return options;
}

// Parses a command's options; exits 0 after printing the usage for --help.
cli::ParsedOptions ParseCommand(const cli::OptionSet& options,
                                const std::vector<std::string>& args) {
  cli::ParsedOptions parsed = options.Parse(args);
  if (parsed.help()) {
    std::cout << kUsage << "\noptions of this command:\n" << options.Help();
    std::exit(0);
  }
  return parsed;
}

int Detect(const std::vector<std::string>& args) {
  cli::OptionSet declared;
  declared.Positionals("IMAGE", 0, 1).Value("--tag-size-mm", "S", "edge of the tags' black square");
  DeclareIntrinsics(declared);
  DeclareDetector(declared);
  declared.Value("--sigma-px", "P", "corner noise for the pose covariance (default 0.1 px)")
      .Flag("--json", "print JSON");
  const cli::ParsedOptions parsed = ParseCommand(declared, args);
  const TagDetectorOptions detector_options = DetectorOptions(parsed);
  TagPoseOptions pose_options;
  pose_options.sigma_px = parsed.Number("--sigma-px", pose_options.sigma_px);
  const std::optional<double> tag_size = parsed.Number("--tag-size-mm");
  const bool json = parsed.Flag("--json");
  if (parsed.positionals().empty()) RefuseCommandLine("detect needs an IMAGE");
  const std::optional<std::string> image_path = parsed.positionals().front();
  if (!tag_size || !(*tag_size > 0)) RefuseCommandLine("--tag-size-mm must be given and positive");

  const CameraIntrinsics intrinsics = LoadIntrinsics(parsed);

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
    RefuseCommandLine(e.what());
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
  cli::OptionSet declared;
  declared.Value("--images", "DIR", "the folder of images")
      .Repeated("--layout", "L.json", "a tag body's layout file")
      .Value("--tag-size-mm", "S", "or single tags of this size (mm)");
  DeclareIntrinsics(declared);
  DeclareDetector(declared);
  declared.Flag("--json", "print JSON");
  const cli::ParsedOptions parsed = ParseCommand(declared, args);
  const TagDetectorOptions detector_options = DetectorOptions(parsed);
  const std::optional<std::string> folder = parsed.Get("--images");
  const std::optional<double> tag_size = parsed.Number("--tag-size-mm");
  const std::vector<std::string> layout_paths = parsed.All("--layout");
  const bool json = parsed.Flag("--json");
  if (!folder) RefuseCommandLine("noise needs --images DIR");
  if (layout_paths.empty() == !tag_size)
    RefuseCommandLine("give either --layout (one or more) or --tag-size-mm, not both nor neither");
  if (tag_size && !(*tag_size > 0)) RefuseCommandLine("--tag-size-mm must be positive");
  const CameraIntrinsics intrinsics = LoadIntrinsics(parsed);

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
    RefuseCommandLine(e.what());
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
  if (args.empty()) RefuseCommandLine("no command");
  if (args[0] == "--help" || args[0] == "-h") {
    std::cout << kUsage;
    return 0;
  }
  try {
    if (args[0] == "detect") return Detect({args.begin() + 1, args.end()});
    if (args[0] == "noise") return Noise({args.begin() + 1, args.end()});
  } catch (const cli::UsageError& e) {
    RefuseCommandLine(e.what());
  }
  RefuseCommandLine("unknown command '" + args[0] + "'");
}
