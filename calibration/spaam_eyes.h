#pragma once
// Both eyes of one HMD in one versioned file: what `ostnav-calibrate hmd` writes and what the HMD
// client's scene reads for its eye projection ("eyes": {"spaam": {"file": "hmd-eyes.json"}} in a
// scene config, hmd_client/scene_config.h).
//
//   {
//     "format": "ostnav-hmd-eyes", "version": 1,
//     "width": 1280, "height": 720,              display pixels of each eye
//     "point_in_front_in_hmd": [x, y, z],        a point both eyes see in front (chooses G's sign)
//     "left":  {"matrix": [12 numbers, row-major], "rms_px": 0.9, "alignments": 20},
//     "right": {...}                             either eye may be missing until it is calibrated
//   }
//
// Calibrating one eye keeps the other eye of the file it replaces; the file is written atomically
// and the previous version kept (core/atomic_file.h).

#include "calibration/spaam.h"

#include <Eigen/Core>

#include <filesystem>
#include <optional>
#include <string>

namespace ostnav {

struct SpaamEyeEntry {
  SpaamMatrix matrix = SpaamMatrix::Zero();  // scaled and signed as SolveSpaam's
  double rms_px = 0;
  int alignments = 0;
};

struct SpaamEyes {
  int width = 0;
  int height = 0;
  Eigen::Vector3d point_in_front_in_hmd{0, 0, 500};
  std::optional<SpaamEyeEntry> left;
  std::optional<SpaamEyeEntry> right;

  // Sets the eye of `calibration` ("left"/"right"). Throws RefusedInput if its display size
  // differs from this file's (a file holds the eyes of one display).
  void Set(const SpaamCalibration& calibration);
};

inline constexpr const char* kSpaamEyesFormat = "ostnav-hmd-eyes";
inline constexpr int kSpaamEyesVersion = 1;

std::string FormatSpaamEyes(const SpaamEyes& eyes);
// Atomic, previous version kept; returns where it was kept. std::invalid_argument for a file with
// no eye, a non-finite matrix or a non-positive display size.
std::optional<std::filesystem::path> SaveSpaamEyes(const std::filesystem::path& path,
                                                   const SpaamEyes& eyes);
// Throws ConfigError (file, field, reason): wrong format or version, a missing or malformed field,
// an unknown key, a matrix that is not 12 finite numbers with a unit third row, no eye at all.
SpaamEyes LoadSpaamEyes(const std::filesystem::path& path);

}  // namespace ostnav
