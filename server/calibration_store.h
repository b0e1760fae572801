#pragma once
// Where accepted calibrations and registrations go: versioned files in the SaveStatic format
// (core/transform_repository.h), written atomically with the previous version kept as path.N
// (core/atomic_file.h), and the value set in the live repository.
//
//   CalibrationStore store(repository, config.calibrations, config_folder / "calibrations");
//   store.Accept("StylusTipToStylus", tip_to_stylus, "pivot capture, 300 poses");
//   store.Reload();   // every calibration file read again into the repository
//
// A transform that one of the known files holds is written back to that file (its other
// transforms kept as they are), so the config that lists the file loads the new version on the
// next start. A transform no file holds goes to <new_folder>/<Name>.json, which is then known
// too (add it to the config's "calibrations" to load it at start).

#include "core/rigid_transform.h"
#include "core/transform_repository.h"

#include <filesystem>
#include <mutex>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

namespace ostnav::server {

class CalibrationStoreError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct AcceptedCalibration {
  std::string name;                // "StylusTipToStylus"
  std::filesystem::path file;      // the file written
  int version = 1;                 // 1 for a new file; N+1 when N earlier versions are kept
  std::filesystem::path previous;  // where the previous version is kept; empty for a new file
};

class CalibrationStore {
 public:
  CalibrationStore(TransformRepository& repository, std::vector<std::filesystem::path> files,
                   std::filesystem::path new_folder);

  // Sets `name` (FromToTo) to `value` in the repository and writes it. Throws
  // CalibrationStoreError naming the transform (and the file) if the repository refuses it
  // (not rigid, a live transform, a cycle) or the file cannot be written; when the write fails
  // the repository keeps the new value and the message says so.
  AcceptedCalibration Accept(std::string_view name, const Rigid3& value, std::string_view source);

  // Reads every known file (or only `file`, which must be known) into the repository again.
  // Returns the files read. Throws CalibrationStoreError with the file and the reason; files
  // before the bad one are loaded (each file is all or nothing).
  std::vector<std::filesystem::path> Reload(const std::filesystem::path& file = {});

  std::vector<std::filesystem::path> files() const;
  // The known file that holds `name` (or its inverse); empty if none.
  std::filesystem::path FileHolding(std::string_view name) const;

 private:
  std::filesystem::path FileHoldingLocked(std::string_view name) const;

  TransformRepository& repository_;
  std::filesystem::path new_folder_;
  mutable std::mutex mutex_;
  std::vector<std::filesystem::path> files_;
};

// How many earlier versions of `path` are kept (path.1, path.2, ...: the highest N).
int KeptVersions(const std::filesystem::path& path);

}  // namespace ostnav::server
