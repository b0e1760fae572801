#include "server/calibration_store.h"

#include "core/logging.h"
#include "core/transform_name.h"

#include <algorithm>
#include <cctype>
#include <system_error>
#include <utility>

namespace ostnav::server {
namespace {

// True if the file (SaveStatic format) defines `name` or its inverse. A file that cannot be read
// holds nothing (Reload reports it).
bool FileHolds(const std::filesystem::path& file, const TransformName& name) {
  TransformRepository scratch;
  try {
    scratch.LoadStatic(file);
  } catch (const std::exception&) {
    return false;
  }
  const std::vector<std::string> names = scratch.Names();
  return std::find(names.begin(), names.end(), name.ToString()) != names.end() ||
         std::find(names.begin(), names.end(), name.Inverse().ToString()) != names.end();
}

}  // namespace

int KeptVersions(const std::filesystem::path& path) {
  const std::filesystem::path folder = path.parent_path().empty() ? "." : path.parent_path();
  std::string prefix = path.filename().string();
  prefix += ".";
  int highest = 0;
  std::error_code error;
  for (const auto& entry : std::filesystem::directory_iterator(folder, error)) {
    const std::string file = entry.path().filename().string();
    if (file.size() <= prefix.size() || file.compare(0, prefix.size(), prefix) != 0) continue;
    const std::string digits = file.substr(prefix.size());
    if (!std::all_of(digits.begin(), digits.end(),
                     [](unsigned char c) { return std::isdigit(c) != 0; }) ||
        digits.size() > 6) {
      continue;
    }
    highest = std::max(highest, std::stoi(digits));
  }
  return highest;
}

CalibrationStore::CalibrationStore(TransformRepository& repository,
                                   std::vector<std::filesystem::path> files,
                                   std::filesystem::path new_folder)
    : repository_(repository), new_folder_(std::move(new_folder)), files_(std::move(files)) {}

std::vector<std::filesystem::path> CalibrationStore::files() const {
  std::lock_guard lock(mutex_);
  return files_;
}

std::filesystem::path CalibrationStore::FileHolding(std::string_view name) const {
  std::lock_guard lock(mutex_);
  return FileHoldingLocked(name);
}

std::filesystem::path CalibrationStore::FileHoldingLocked(std::string_view name) const {
  const TransformName parsed = TransformName::Parse(name);
  for (const auto& file : files_) {
    if (FileHolds(file, parsed)) return file;
  }
  return {};
}

AcceptedCalibration CalibrationStore::Accept(std::string_view name, const Rigid3& value,
                                             std::string_view source) {
  std::lock_guard lock(mutex_);
  std::string label = "calibration ";
  label += name;
  try {
    TransformName::Parse(name);
  } catch (const TransformNameError& error) {
    throw CalibrationStoreError(label + ": " + error.what());
  }
  try {
    repository_.SetStatic(name, value);
  } catch (const std::exception& error) {
    throw CalibrationStoreError(label + ": refused by the transform repository: " + error.what());
  }

  AcceptedCalibration accepted;
  accepted.name = std::string(name);
  accepted.file = FileHoldingLocked(name);
  const bool known = !accepted.file.empty();
  if (!known) accepted.file = new_folder_ / (accepted.name + ".json");
  try {
    TransformRepository scratch;
    const bool existed = std::filesystem::exists(accepted.file);
    if (existed) scratch.LoadStatic(accepted.file);
    scratch.SetStatic(name, value);
    std::filesystem::create_directories(accepted.file.parent_path());
    scratch.SaveStatic(accepted.file, source);
    const int kept = KeptVersions(accepted.file);
    accepted.version = kept + 1;
    if (existed && kept > 0) {
      std::string previous = accepted.file.string();
      previous += ".";
      previous += std::to_string(kept);
      accepted.previous = previous;
    }
  } catch (const std::exception& error) {
    std::string message = label;
    message += ": set in the running server but NOT written to ";
    message += accepted.file.string();
    message += " (it will be lost at restart): ";
    message += error.what();
    throw CalibrationStoreError(message);
  }
  if (!known) files_.push_back(accepted.file);
  OSTNAV_LOG_INFO(label << " accepted: version " << accepted.version << " in "
                        << accepted.file.string()
                        << (accepted.previous.empty() ? "" : ", previous kept as ")
                        << accepted.previous.string());
  return accepted;
}

std::vector<std::filesystem::path> CalibrationStore::Reload(const std::filesystem::path& file) {
  std::lock_guard lock(mutex_);
  std::vector<std::filesystem::path> to_read;
  if (file.empty()) {
    to_read = files_;
  } else {
    if (std::find(files_.begin(), files_.end(), file) == files_.end()) {
      std::string message = "reload: ";
      message += file.string();
      message += " is not a calibration file of this server";
      throw CalibrationStoreError(message);
    }
    to_read = {file};
  }
  for (const auto& path : to_read) {
    try {
      repository_.LoadStatic(path);
    } catch (const std::exception& error) {
      std::string message = "reload: ";
      message += error.what();
      throw CalibrationStoreError(message);
    }
    OSTNAV_LOG_INFO("calibration reloaded from " << path.string());
  }
  return to_read;
}

}  // namespace ostnav::server
