#include "calibration/spaam_eyes.h"

#include "core/atomic_file.h"
#include "core/config_reader.h"
#include "core/refused_input.h"
#include "core/rigid_transform.h"

#include <cmath>
#include <stdexcept>

namespace ostnav {
namespace {

void AppendEye(std::string& text, const char* name, const SpaamEyeEntry& eye) {
  text += ",\n  \"";
  text += name;
  text += "\": {\n    \"matrix\": [";
  for (int r = 0; r < 3; ++r) {
    text += "\n      ";
    for (int c = 0; c < 4; ++c) {
      text += FormatShortest(eye.matrix(r, c));
      if (r < 2 || c < 3) text += c < 3 ? ", " : ",";
    }
  }
  text += "\n    ],\n    \"rms_px\": ";
  text += FormatShortest(eye.rms_px);
  text += ",\n    \"alignments\": ";
  text += std::to_string(eye.alignments);
  text += "\n  }";
}

SpaamEyeEntry ReadEye(const ConfigNode& node) {
  SpaamEyeEntry eye;
  const std::vector<double> numbers = node.Required<std::vector<double>>("matrix");
  if (numbers.size() != 12) {
    node.FailAt("matrix",
                "expected 12 numbers (3x4 row-major), found " + std::to_string(numbers.size()));
  }
  for (int i = 0; i < 12; ++i) eye.matrix(i / 4, i % 4) = numbers[static_cast<std::size_t>(i)];
  if (!eye.matrix.allFinite()) node.FailAt("matrix", "numbers must be finite");
  if (std::abs(eye.matrix.row(2).head<3>().norm() - 1.0) > 1e-6) {
    node.FailAt("matrix", "third row's first three numbers must have unit length (as saved)");
  }
  eye.rms_px = node.Required<double>("rms_px", InRange(0.0, 1e6));
  eye.alignments = node.Required<int>("alignments", AtLeast(0));
  node.RejectUnknownKeys();
  return eye;
}

}  // namespace

void SpaamEyes::Set(const SpaamCalibration& calibration) {
  if (width != 0 && (calibration.width != width || calibration.height != height)) {
    throw RefusedInput("SPAAM eyes: the " + calibration.eye + " eye was calibrated on a " +
                       std::to_string(calibration.width) + "x" +
                       std::to_string(calibration.height) + " display, the file holds " +
                       std::to_string(width) + "x" + std::to_string(height) +
                       "; calibrate both eyes again (--eye both)");
  }
  width = calibration.width;
  height = calibration.height;
  const SpaamEyeEntry entry{calibration.matrix, calibration.rms_px, calibration.alignments};
  if (calibration.eye == "left") {
    left = entry;
  } else if (calibration.eye == "right") {
    right = entry;
  } else {
    throw std::invalid_argument("SpaamEyes::Set: eye must be \"left\" or \"right\"");
  }
}

std::string FormatSpaamEyes(const SpaamEyes& eyes) {
  std::string text = "{\n  \"format\": \"";
  text += kSpaamEyesFormat;
  text += "\",\n  \"version\": ";
  text += std::to_string(kSpaamEyesVersion);
  text += ",\n  \"width\": ";
  text += std::to_string(eyes.width);
  text += ",\n  \"height\": ";
  text += std::to_string(eyes.height);
  text += ",\n  \"point_in_front_in_hmd\": [";
  for (int i = 0; i < 3; ++i) {
    text += FormatShortest(eyes.point_in_front_in_hmd[i]);
    if (i < 2) text += ", ";
  }
  text += "]";
  if (eyes.left) AppendEye(text, "left", *eyes.left);
  if (eyes.right) AppendEye(text, "right", *eyes.right);
  text += "\n}\n";
  return text;
}

std::optional<std::filesystem::path> SaveSpaamEyes(const std::filesystem::path& path,
                                                   const SpaamEyes& eyes) {
  if (!eyes.left && !eyes.right) throw std::invalid_argument("SaveSpaamEyes: no eye to save");
  if (eyes.width <= 0 || eyes.height <= 0) {
    throw std::invalid_argument("SaveSpaamEyes: the display size must be positive");
  }
  for (const auto* eye : {&eyes.left, &eyes.right}) {
    if (*eye && !(*eye)->matrix.allFinite()) {
      throw std::invalid_argument("SaveSpaamEyes: a matrix is not finite");
    }
  }
  if (!eyes.point_in_front_in_hmd.allFinite()) {
    throw std::invalid_argument("SaveSpaamEyes: point_in_front_in_hmd is not finite");
  }
  return WriteFileAtomically(path, FormatSpaamEyes(eyes), /*keep_previous=*/true);
}

SpaamEyes LoadSpaamEyes(const std::filesystem::path& path) {
  const ConfigNode root = LoadConfigFile(path);
  root.Required<std::string>("format", OneOf({kSpaamEyesFormat}));
  root.Required<int>("version", OneOf({kSpaamEyesVersion}));
  SpaamEyes eyes;
  eyes.width = root.Required<int>("width", InRange(1, 16384));
  eyes.height = root.Required<int>("height", InRange(1, 16384));
  const std::vector<double> front = root.Required<std::vector<double>>("point_in_front_in_hmd");
  if (front.size() != 3) root.FailAt("point_in_front_in_hmd", "expected 3 numbers (mm)");
  eyes.point_in_front_in_hmd = {front[0], front[1], front[2]};
  if (root.Has("left")) eyes.left = ReadEye(root.Child("left"));
  if (root.Has("right")) eyes.right = ReadEye(root.Child("right"));
  if (!eyes.left && !eyes.right) {
    root.FailAt("left", "the file holds no eye (needs \"left\", \"right\" or both)");
  }
  root.RejectUnknownKeys();
  return eyes;
}

}  // namespace ostnav
