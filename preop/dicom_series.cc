#include "preop/dicom_series.h"

#include "core/logging.h"
#include "core/rigid_transform.h"

#include <gdcmImage.h>
#include <gdcmImageReader.h>
#include <gdcmStringFilter.h>
#include <gdcmTag.h>
#include <gdcmTrace.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace ostnav::preop {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void Fail(const fs::path& folder, const std::string& reason) {
  std::string message = folder.string();
  message += ": ";
  message += reason;
  throw VolumeFileError(message);
}

std::string Name(const fs::path& file) {
  return file.filename().string();
}

// One slice file, decoded.
struct Slice {
  fs::path file;
  std::string series_uid;
  int columns = 0;                                              // along i
  int rows = 0;                                                 // along j
  Eigen::Vector3d position = Eigen::Vector3d::Zero();           // ImagePositionPatient, LPS mm
  Eigen::Vector3d row_direction = Eigen::Vector3d::UnitX();     // along i
  Eigen::Vector3d column_direction = Eigen::Vector3d::UnitY();  // along j
  Eigen::Vector2d pixel_spacing = Eigen::Vector2d::Ones();      // along i, j
  std::vector<float> hu;
  double along_normal = 0;  // position projected on the slice normal
};

std::string Text(const gdcm::StringFilter& filter, const gdcm::DataSet& data, uint16_t group,
                 uint16_t element) {
  const gdcm::Tag tag(group, element);
  if (!data.FindDataElement(tag)) return "";
  std::string value = filter.ToString(tag);
  while (!value.empty() && (value.back() == ' ' || value.back() == '\0')) value.pop_back();
  return value;
}

// Reads `file` as a slice. An empty optional for a file that is not a DICOM image at all
// (skipped); throws for a DICOM image that cannot be used.
std::optional<Slice> ReadSlice(const fs::path& folder, const fs::path& file) {
  gdcm::ImageReader reader;
  reader.SetFileName(file.c_str());
  if (!reader.Read()) return std::nullopt;
  const gdcm::Image& image = reader.GetImage();
  const gdcm::DataSet& data = reader.GetFile().GetDataSet();
  gdcm::StringFilter filter;
  filter.SetFile(reader.GetFile());

  Slice slice;
  slice.file = file;
  slice.series_uid = Text(filter, data, 0x0020, 0x000e);
  const unsigned int* dims = image.GetDimensions();
  if (image.GetNumberOfDimensions() == 3 && dims[2] > 1) {
    Fail(folder, Name(file) + " is a multi-frame image (" + std::to_string(dims[2]) +
                     " frames); only one slice per file is supported");
  }
  slice.columns = static_cast<int>(dims[0]);
  slice.rows = static_cast<int>(dims[1]);
  if (!data.FindDataElement(gdcm::Tag(0x0020, 0x0032)) ||
      !data.FindDataElement(gdcm::Tag(0x0020, 0x0037))) {
    Fail(folder, Name(file) +
                     " has no ImagePositionPatient or ImageOrientationPatient: where its voxels "
                     "are in the patient is unknown");
  }
  const double* origin = image.GetOrigin();
  const double* cosines = image.GetDirectionCosines();
  const double* spacing = image.GetSpacing();
  slice.position = {origin[0], origin[1], origin[2]};
  slice.row_direction = {cosines[0], cosines[1], cosines[2]};
  slice.column_direction = {cosines[3], cosines[4], cosines[5]};
  slice.pixel_spacing = {spacing[0], spacing[1]};
  if (std::abs(slice.row_direction.norm() - 1) > 1e-3 ||
      std::abs(slice.column_direction.norm() - 1) > 1e-3 ||
      std::abs(slice.row_direction.dot(slice.column_direction)) > 1e-3) {
    Fail(folder, Name(file) + ": ImageOrientationPatient is not two orthogonal unit vectors");
  }
  slice.row_direction.normalize();
  slice.column_direction.normalize();

  const gdcm::PixelFormat format = image.GetPixelFormat();
  if (format.GetSamplesPerPixel() != 1) {
    Fail(folder, Name(file) + " is a colour image; a CT slice has one value per pixel");
  }
  const std::size_t count = static_cast<std::size_t>(slice.columns) * slice.rows;
  std::vector<char> buffer(image.GetBufferLength());
  if (!image.GetBuffer(buffer.data())) {
    Fail(folder, Name(file) + ": its pixel data cannot be decoded (truncated or corrupt)");
  }
  const int bytes = format.GetBitsAllocated() / 8;
  if (bytes != 1 && bytes != 2 && bytes != 4) {
    Fail(folder, Name(file) + ": " + std::to_string(format.GetBitsAllocated()) +
                     " bits per pixel are not supported");
  }
  if (buffer.size() < count * bytes) {
    Fail(folder, Name(file) + ": its pixel data is truncated (" + std::to_string(buffer.size()) +
                     " bytes for " + std::to_string(count) + " pixels)");
  }
  const bool is_signed = format.GetPixelRepresentation() == 1;
  const double slope = image.GetSlope();
  const double intercept = image.GetIntercept();
  slice.hu.resize(count);
  for (std::size_t n = 0; n < count; ++n) {
    double stored = 0;
    const char* at = buffer.data() + n * bytes;
    if (bytes == 1) {
      stored = is_signed ? static_cast<double>(*reinterpret_cast<const int8_t*>(at))
                         : static_cast<double>(*reinterpret_cast<const uint8_t*>(at));
    } else if (bytes == 2) {
      int16_t s;
      uint16_t u;
      std::memcpy(&s, at, 2);
      std::memcpy(&u, at, 2);
      stored = is_signed ? s : u;
    } else {
      int32_t s;
      uint32_t u;
      std::memcpy(&s, at, 4);
      std::memcpy(&u, at, 4);
      stored = is_signed ? static_cast<double>(s) : static_cast<double>(u);
    }
    slice.hu[n] = static_cast<float>(stored * slope + intercept);
  }
  return slice;
}

// Every slice must have the first one's size, orientation and pixel spacing.
void CheckSameGrid(const fs::path& folder, const std::vector<Slice>& slices) {
  const Slice& first = slices.front();
  for (const Slice& s : slices) {
    if (s.columns != first.columns || s.rows != first.rows) {
      Fail(folder, Name(s.file) + " is " + std::to_string(s.columns) + " x " +
                       std::to_string(s.rows) + " pixels, " + Name(first.file) + " is " +
                       std::to_string(first.columns) + " x " + std::to_string(first.rows));
    }
    if ((s.row_direction - first.row_direction).norm() > 1e-4 ||
        (s.column_direction - first.column_direction).norm() > 1e-4) {
      Fail(folder,
           Name(s.file) + " and " + Name(first.file) + " have different ImageOrientationPatient");
    }
    if ((s.pixel_spacing - first.pixel_spacing).norm() > 1e-4) {
      Fail(folder, Name(s.file) + " and " + Name(first.file) + " have different PixelSpacing");
    }
  }
}

// The slice spacing, after checking that the sorted slices are evenly stacked along the normal.
double CheckedSliceSpacing(const fs::path& folder, const std::vector<Slice>& slices,
                           const Eigen::Vector3d& normal, std::size_t skipped) {
  if (slices.size() == 1) return 1.0;
  std::vector<double> gaps;
  for (std::size_t n = 0; n + 1 < slices.size(); ++n) {
    gaps.push_back(slices[n + 1].along_normal - slices[n].along_normal);
  }
  std::vector<double> sorted = gaps;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median = sorted[sorted.size() / 2];
  const std::string skipped_note =
      skipped == 0
          ? ""
          : " (" + std::to_string(skipped) + " files in the folder are not readable DICOM images)";
  for (std::size_t n = 0; n < gaps.size(); ++n) {
    const std::string between = Name(slices[n].file) + " and " + Name(slices[n + 1].file);
    if (gaps[n] < 1e-3) Fail(folder, between + " are at the same position");
    if (std::abs(gaps[n] - median) <= std::max(0.01, 0.01 * median)) continue;
    const double ratio = gaps[n] / median;
    if (ratio > 1.5 && std::abs(ratio - std::round(ratio)) < 0.1) {
      Fail(folder, "missing slices: " + std::to_string(static_cast<int>(std::round(ratio)) - 1) +
                       " between " + between + " (gap " + FormatShortest(gaps[n]) +
                       " mm, slice spacing " + FormatShortest(median) + " mm)" + skipped_note);
    }
    Fail(folder, "non-uniform slice spacing: " + FormatShortest(gaps[n]) + " mm between " +
                     between + ", " + FormatShortest(median) + " mm elsewhere" + skipped_note);
  }
  for (const Slice& s : slices) {
    const Eigen::Vector3d offset = s.position - slices.front().position;
    if ((offset - offset.dot(normal) * normal).norm() > 0.05) {
      Fail(folder, Name(s.file) +
                       " is shifted sideways from the first slice: the slices are not stacked "
                       "along their normal (gantry tilt is not supported)");
    }
  }
  return median;
}

}  // namespace

CtVolume ReadDicomSeries(const fs::path& folder) {
  if (!fs::is_directory(folder)) Fail(folder, "is not a folder");
  // GDCM's own warnings (to stderr, process-wide) would repeat what is reported here.
  gdcm::Trace::WarningOff();
  std::vector<fs::path> files;
  for (const fs::directory_entry& entry : fs::directory_iterator(folder)) {
    if (entry.is_regular_file()) files.push_back(entry.path());
  }
  if (files.empty()) Fail(folder, "holds no files (expected a DICOM series)");
  std::sort(files.begin(), files.end());

  std::vector<Slice> slices;
  std::vector<std::string> skipped;
  for (const fs::path& file : files) {
    std::optional<Slice> slice = ReadSlice(folder, file);
    if (slice) {
      slices.push_back(std::move(*slice));
    } else {
      skipped.push_back(Name(file));
    }
  }
  if (slices.empty()) {
    Fail(folder, "holds no DICOM images (" + std::to_string(files.size()) +
                     " files, none readable as a DICOM image, e.g. " + skipped.front() + ")");
  }
  for (const std::string& name : skipped) {
    OSTNAV_LOG_WARNING(folder.string() << ": skipped " << name << ": not a DICOM image");
  }

  std::map<std::string, int> series;
  for (const Slice& s : slices) ++series[s.series_uid];
  if (series.size() > 1) {
    std::string list;
    for (const auto& [uid, count] : series) {
      if (!list.empty()) list += ", ";
      list += (uid.empty() ? std::string("(no SeriesInstanceUID)") : uid) + ": " +
              std::to_string(count) + " files";
    }
    Fail(folder, "holds " + std::to_string(series.size()) + " series; give a folder with one (" +
                     list + ")");
  }
  CheckSameGrid(folder, slices);
  const Eigen::Vector3d normal =
      slices.front().row_direction.cross(slices.front().column_direction).normalized();
  for (Slice& s : slices) s.along_normal = s.position.dot(normal);
  std::sort(slices.begin(), slices.end(),
            [](const Slice& a, const Slice& b) { return a.along_normal < b.along_normal; });
  const double slice_spacing = CheckedSliceSpacing(folder, slices, normal, skipped.size());

  CtVolume volume;
  VolumeGeometry& g = volume.geometry;
  const Slice& first = slices.front();
  g.size = {first.columns, first.rows, static_cast<int>(slices.size())};
  g.spacing_mm = {first.pixel_spacing.x(), first.pixel_spacing.y(), slice_spacing};
  g.origin_lps_mm = first.position;
  g.direction.col(0) = first.row_direction;
  g.direction.col(1) = first.column_direction;
  g.direction.col(2) = normal;
  const std::string problem = g.Problem();
  if (!problem.empty()) Fail(folder, problem);
  volume.hu.reserve(g.VoxelCount());
  for (const Slice& s : slices) volume.hu.insert(volume.hu.end(), s.hu.begin(), s.hu.end());
  return volume;
}

}  // namespace ostnav::preop
