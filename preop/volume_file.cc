#include "preop/volume_file.h"

#include "core/atomic_file.h"
#include "core/rigid_transform.h"
#include "preop/dicom_series.h"
#include "preop/vtk_error_catcher.h"

#include <vtkDataArray.h>
#include <vtkImageData.h>
#include <vtkMatrix4x4.h>
#include <vtkMetaImageReader.h>
#include <vtkNIFTIImageHeader.h>
#include <vtkNIFTIImageReader.h>
#include <vtkNrrdReader.h>
#include <vtkPointData.h>
#include <vtkSmartPointer.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>
#include <system_error>

namespace ostnav::preop {
namespace {

namespace fs = std::filesystem;

[[noreturn]] void Fail(const fs::path& path, const std::string& reason) {
  std::string message = path.string();
  message += ": ";
  message += reason;
  throw VolumeFileError(message);
}

std::string Lower(std::string text) {
  std::transform(text.begin(), text.end(), text.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return text;
}

std::string TrimSpaces(const std::string& text) {
  const std::size_t first = text.find_first_not_of(" \t\r");
  if (first == std::string::npos) return "";
  const std::size_t last = text.find_last_not_of(" \t\r");
  return text.substr(first, last - first + 1);
}

// Numbers in `text`, separated by spaces, commas or parentheses.
std::vector<double> Numbers(const fs::path& path, const std::string& field,
                            const std::string& text) {
  std::string cleaned = text;
  for (char& c : cleaned) {
    if (c == ',' || c == '(' || c == ')') c = ' ';
  }
  std::istringstream in(cleaned);
  std::vector<double> values;
  std::string token;
  while (in >> token) {
    char* end = nullptr;
    const double value = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0' || !std::isfinite(value)) {
      Fail(path, field + ": '" + token + "' is not a finite number");
    }
    values.push_back(value);
  }
  return values;
}

std::vector<double> NumbersOfCount(const fs::path& path, const std::string& field,
                                   const std::string& text, std::size_t count) {
  std::vector<double> values = Numbers(path, field, text);
  if (values.size() != count) {
    Fail(path, field + ": expected " + std::to_string(count) + " numbers, found " +
                   std::to_string(values.size()));
  }
  return values;
}

std::uintmax_t FileSize(const fs::path& path) {
  std::error_code error;
  const std::uintmax_t size = fs::file_size(path, error);
  if (error) Fail(path, "cannot be read (" + error.message() + ")");
  return size;
}

void RequireNonEmptyFile(const fs::path& path) {
  if (!fs::exists(path)) Fail(path, "does not exist");
  if (!fs::is_regular_file(path)) Fail(path, "is not a file");
  if (FileSize(path) == 0) Fail(path, "is empty");
}

// The voxels of a VTK image into `volume.hu`, checked against the geometry read from the header.
void CopyVoxels(const fs::path& path, vtkImageData* image, const VolumeGeometry& geometry,
                double slope, double intercept, std::vector<float>& into) {
  int dims[3] = {0, 0, 0};
  image->GetDimensions(dims);
  if (dims[0] != geometry.size.x() || dims[1] != geometry.size.y() ||
      dims[2] != geometry.size.z()) {
    Fail(path, "the reader found " + std::to_string(dims[0]) + " x " + std::to_string(dims[1]) +
                   " x " + std::to_string(dims[2]) + " voxels, the header says " +
                   std::to_string(geometry.size.x()) + " x " + std::to_string(geometry.size.y()) +
                   " x " + std::to_string(geometry.size.z()));
  }
  vtkDataArray* scalars = image->GetPointData()->GetScalars();
  if (scalars == nullptr) Fail(path, "holds no voxel values");
  if (scalars->GetNumberOfComponents() != 1) {
    Fail(path, "has " + std::to_string(scalars->GetNumberOfComponents()) +
                   " values per voxel; a CT has one");
  }
  const std::size_t count = geometry.VoxelCount();
  if (static_cast<std::size_t>(scalars->GetNumberOfTuples()) != count) {
    Fail(path, "holds fewer voxel values than its size says");
  }
  into.resize(count);
  for (std::size_t n = 0; n < count; ++n) {
    const double value = scalars->GetTuple1(static_cast<vtkIdType>(n)) * slope + intercept;
    if (!std::isfinite(value)) Fail(path, "voxel " + std::to_string(n) + " is not finite");
    into[n] = static_cast<float>(value);
  }
}

void CheckGeometry(const fs::path& path, const VolumeGeometry& geometry) {
  const std::string problem = geometry.Problem();
  if (!problem.empty()) Fail(path, problem);
}

// ----------------------------------------------------------------------------------------------
// MetaImage

struct MetaHeader {
  std::map<std::string, std::string> fields;  // key -> value, keys as written
  std::uintmax_t header_bytes = 0;            // up to and including the ElementDataFile line
};

MetaHeader ReadMetaHeader(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(path, "cannot be opened");
  MetaHeader header;
  std::string line;
  while (std::getline(in, line)) {
    header.header_bytes += line.size() + 1;
    if (header.header_bytes > (1u << 20)) break;
    const std::size_t equals = line.find('=');
    if (equals == std::string::npos) {
      Fail(path, "is not a MetaImage file (a header line without '=')");
    }
    const std::string key = TrimSpaces(line.substr(0, equals));
    header.fields[key] = TrimSpaces(line.substr(equals + 1));
    if (key == "ElementDataFile") return header;
  }
  Fail(path, "is not a MetaImage file (no ElementDataFile line ends the header)");
}

std::size_t MetaElementBytes(const fs::path& path, const std::string& type) {
  static const std::map<std::string, std::size_t> kBytes = {
      {"MET_CHAR", 1}, {"MET_UCHAR", 1}, {"MET_SHORT", 2},     {"MET_USHORT", 2},
      {"MET_INT", 4},  {"MET_UINT", 4},  {"MET_FLOAT", 4},     {"MET_DOUBLE", 8},
      {"MET_LONG", 4}, {"MET_ULONG", 4}, {"MET_LONG_LONG", 8}, {"MET_ULONG_LONG", 8}};
  const auto it = kBytes.find(type);
  if (it == kBytes.end()) Fail(path, "ElementType '" + type + "' is not a scalar voxel type");
  return it->second;
}

VolumeGeometry MetaGeometry(const fs::path& path, const MetaHeader& header) {
  const auto find = [&](std::initializer_list<const char*> keys) -> const std::string* {
    for (const char* key : keys) {
      const auto it = header.fields.find(key);
      if (it != header.fields.end()) return &it->second;
    }
    return nullptr;
  };
  const std::string* ndims = find({"NDims"});
  if (ndims == nullptr) Fail(path, "is not a MetaImage file (no NDims)");
  if (TrimSpaces(*ndims) != "3") Fail(path, "NDims is " + *ndims + "; a CT volume has 3");
  VolumeGeometry geometry;
  const std::string* dims = find({"DimSize"});
  if (dims == nullptr) Fail(path, "has no DimSize");
  const std::vector<double> size = NumbersOfCount(path, "DimSize", *dims, 3);
  for (int a = 0; a < 3; ++a) {
    if (size[a] < 1 || size[a] > 100000 || size[a] != std::floor(size[a])) {
      Fail(path, "DimSize: " + *dims + " is not three positive whole numbers");
    }
    geometry.size[a] = static_cast<int>(size[a]);
  }
  if (const std::string* spacing = find({"ElementSpacing", "ElementSize"})) {
    const std::vector<double> s = NumbersOfCount(path, "ElementSpacing", *spacing, 3);
    geometry.spacing_mm = {s[0], s[1], s[2]};
  }
  if (const std::string* offset = find({"Offset", "Position", "Origin"})) {
    const std::vector<double> o = NumbersOfCount(path, "Offset", *offset, 3);
    geometry.origin_lps_mm = {o[0], o[1], o[2]};
  }
  if (const std::string* matrix = find({"TransformMatrix", "Rotation", "Orientation"})) {
    const std::vector<double> m = NumbersOfCount(path, "TransformMatrix", *matrix, 9);
    // Three numbers per index axis: its direction (ITK's MetaImageIO reads them so).
    for (int axis = 0; axis < 3; ++axis) {
      geometry.direction.col(axis) = Eigen::Vector3d(m[3 * axis], m[3 * axis + 1], m[3 * axis + 2]);
    }
  }
  CheckGeometry(path, geometry);
  return geometry;
}

// The voxel bytes must all be there: VTK's reader would otherwise pad a truncated file silently.
void CheckMetaDataSize(const fs::path& path, const MetaHeader& header,
                       const VolumeGeometry& geometry) {
  const auto type = header.fields.find("ElementType");
  if (type == header.fields.end()) Fail(path, "has no ElementType");
  const auto channels = header.fields.find("ElementNumberOfChannels");
  if (channels != header.fields.end() && TrimSpaces(channels->second) != "1") {
    Fail(path, "has " + channels->second + " values per voxel; a CT has one");
  }
  const auto compressed = header.fields.find("CompressedData");
  if (compressed != header.fields.end() && Lower(compressed->second) == "true") {
    return;  // zlib's own checks catch a truncated stream (the reader reports an error)
  }
  const std::uintmax_t expected = geometry.VoxelCount() * MetaElementBytes(path, type->second);
  const std::string data_file = header.fields.at("ElementDataFile");
  std::uintmax_t available = 0;
  if (data_file == "LOCAL") {
    const std::uintmax_t size = FileSize(path);
    available = size > header.header_bytes ? size - header.header_bytes : 0;
  } else {
    const fs::path raw = path.parent_path() / data_file;
    if (!fs::exists(raw)) Fail(path, "its data file " + raw.string() + " does not exist");
    available = FileSize(raw);
  }
  if (available < expected) {
    Fail(path, "is truncated: " + std::to_string(expected) + " bytes of voxel data expected, " +
                   std::to_string(available) + " found");
  }
}

CtVolume ReadMetaImage(const fs::path& path) {
  RequireNonEmptyFile(path);
  const MetaHeader header = ReadMetaHeader(path);
  CtVolume volume;
  volume.geometry = MetaGeometry(path, header);
  CheckMetaDataSize(path, header, volume.geometry);

  vtkNew<vtkMetaImageReader> reader;
  const vtkSmartPointer<VtkErrorCatcher> errors = VtkErrorCatcher::Watch(reader);
  reader->SetFileName(path.c_str());
  reader->Update();
  if (errors->HasErrors()) Fail(path, "cannot be read: " + errors->errors());
  CopyVoxels(path, reader->GetOutput(), volume.geometry, 1.0, 0.0, volume.hu);
  return volume;
}

// ----------------------------------------------------------------------------------------------
// NRRD

CtVolume ReadNrrd(const fs::path& path) {
  RequireNonEmptyFile(path);
  std::ifstream in(path, std::ios::binary);
  std::string line;
  std::getline(in, line);
  if (line.rfind("NRRD", 0) != 0) Fail(path, "is not a NRRD file (no NRRD magic)");
  std::map<std::string, std::string> fields;
  while (std::getline(in, line) && !TrimSpaces(line).empty()) {
    if (line[0] == '#') continue;
    const std::size_t colon = line.find(':');
    if (colon == std::string::npos) continue;
    fields[Lower(TrimSpaces(line.substr(0, colon)))] =
        TrimSpaces(line.substr(colon + 1 + (line.size() > colon + 1 && line[colon + 1] == '=')));
  }
  CtVolume volume;
  VolumeGeometry& geometry = volume.geometry;
  if (fields.count("dimension") == 0 || TrimSpaces(fields["dimension"]) != "3") {
    Fail(path, "dimension is not 3; a CT volume has 3");
  }
  const std::vector<double> sizes = NumbersOfCount(path, "sizes", fields["sizes"], 3);
  for (int a = 0; a < 3; ++a) geometry.size[a] = static_cast<int>(sizes[a]);
  bool ras = false;
  if (fields.count("space") != 0) {
    const std::string space = Lower(fields["space"]);
    if (space == "right-anterior-superior" || space == "ras") {
      ras = true;
    } else if (space != "left-posterior-superior" && space != "lps") {
      Fail(path, "space '" + fields["space"] + "' is neither LPS nor RAS");
    }
  }
  if (fields.count("space directions") != 0) {
    const std::vector<double> d =
        NumbersOfCount(path, "space directions", fields["space directions"], 9);
    for (int axis = 0; axis < 3; ++axis) {
      const Eigen::Vector3d column(d[3 * axis], d[3 * axis + 1], d[3 * axis + 2]);
      geometry.spacing_mm[axis] = column.norm();
      if (geometry.spacing_mm[axis] > 0) geometry.direction.col(axis) = column.normalized();
    }
  } else if (fields.count("spacings") != 0) {
    const std::vector<double> s = NumbersOfCount(path, "spacings", fields["spacings"], 3);
    geometry.spacing_mm = {s[0], s[1], s[2]};
  }
  if (fields.count("space origin") != 0) {
    const std::vector<double> o = NumbersOfCount(path, "space origin", fields["space origin"], 3);
    geometry.origin_lps_mm = {o[0], o[1], o[2]};
  }
  if (ras) {
    const Eigen::Matrix3d ras_to_lps = Eigen::Vector3d(-1, -1, 1).asDiagonal();
    geometry.direction = ras_to_lps * geometry.direction;
    geometry.origin_lps_mm = ras_to_lps * geometry.origin_lps_mm;
  }
  CheckGeometry(path, geometry);

  // Raw data is read here (VTK 9.1's vtkNrrdReader drops an axis of some raw files); other
  // encodings (gzip, ...) go through vtkNrrdReader.
  const std::string encoding = Lower(fields.count("encoding") != 0 ? fields["encoding"] : "raw");
  if (encoding == "raw" && fields.count("data file") == 0 && fields.count("datafile") == 0) {
    static const std::map<std::string, int> kTypes = {
        {"short", 2},   {"int16", 2},   {"signed short", 2},
        {"ushort", -2}, {"uint16", -2}, {"unsigned short", -2},
        {"uchar", -1},  {"uint8", -1},  {"unsigned char", -1},
        {"int", 4},     {"int32", 4},   {"float", 0}};
    const auto type = kTypes.find(Lower(fields["type"]));
    if (type == kTypes.end()) Fail(path, "type '" + fields["type"] + "' is not supported");
    if (fields.count("endian") != 0 && Lower(fields["endian"]) != "little") {
      Fail(path, "big-endian data is not supported");
    }
    const std::size_t bytes =
        type->second == 0 ? 4 : static_cast<std::size_t>(std::abs(type->second));
    const std::size_t count = geometry.VoxelCount();
    std::string data(count * bytes, '\0');
    in.read(data.data(), static_cast<std::streamsize>(data.size()));
    if (static_cast<std::size_t>(in.gcount()) != data.size()) {
      Fail(path, "is truncated: " + std::to_string(data.size()) +
                     " bytes of voxel data expected, " + std::to_string(in.gcount()) + " found");
    }
    volume.hu.resize(count);
    for (std::size_t n = 0; n < count; ++n) {
      const char* at = data.data() + n * bytes;
      switch (type->second) {
        case 2: {
          int16_t v;
          std::memcpy(&v, at, 2);
          volume.hu[n] = v;
          break;
        }
        case -2: {
          uint16_t v;
          std::memcpy(&v, at, 2);
          volume.hu[n] = v;
          break;
        }
        case -1: {
          uint8_t v;
          std::memcpy(&v, at, 1);
          volume.hu[n] = v;
          break;
        }
        case 4: {
          int32_t v;
          std::memcpy(&v, at, 4);
          volume.hu[n] = static_cast<float>(v);
          break;
        }
        default: {
          float v;
          std::memcpy(&v, at, 4);
          volume.hu[n] = v;
          break;
        }
      }
      if (!std::isfinite(volume.hu[n])) Fail(path, "voxel " + std::to_string(n) + " is not finite");
    }
    return volume;
  }

  vtkNew<vtkNrrdReader> reader;
  const vtkSmartPointer<VtkErrorCatcher> errors = VtkErrorCatcher::Watch(reader);
  reader->SetFileName(path.c_str());
  reader->Update();
  if (errors->HasErrors()) Fail(path, "cannot be read: " + errors->errors());
  CopyVoxels(path, reader->GetOutput(), geometry, 1.0, 0.0, volume.hu);
  return volume;
}

// ----------------------------------------------------------------------------------------------
// NIfTI

CtVolume ReadNifti(const fs::path& path) {
  RequireNonEmptyFile(path);
  vtkNew<vtkNIFTIImageReader> reader;
  const vtkSmartPointer<VtkErrorCatcher> errors = VtkErrorCatcher::Watch(reader);
  if (!reader->CanReadFile(path.c_str())) Fail(path, "is not a NIfTI file");
  reader->SetFileName(path.c_str());
  reader->Update();
  if (errors->HasErrors()) Fail(path, "cannot be read: " + errors->errors());
  vtkImageData* image = reader->GetOutput();
  CtVolume volume;
  VolumeGeometry& geometry = volume.geometry;
  int dims[3] = {0, 0, 0};
  image->GetDimensions(dims);
  double spacing[3] = {1, 1, 1};
  image->GetSpacing(spacing);
  geometry.size = {dims[0], dims[1], dims[2]};
  geometry.spacing_mm = {spacing[0], spacing[1], spacing[2]};
  // VTK's reader gives data coordinates (index * spacing, slices reordered so that the matrix is
  // a rotation); the sform or qform maps them to RAS.
  vtkMatrix4x4* to_ras = reader->GetSFormMatrix();
  if (to_ras == nullptr) to_ras = reader->GetQFormMatrix();
  if (to_ras != nullptr) {
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) m(r, c) = to_ras->GetElement(r, c);
    }
    const Eigen::Matrix3d ras_to_lps = Eigen::Vector3d(-1, -1, 1).asDiagonal();
    geometry.direction = ras_to_lps * m.topLeftCorner<3, 3>();
    geometry.origin_lps_mm = ras_to_lps * m.topRightCorner<3, 1>();
  }
  CheckGeometry(path, geometry);
  const double slope = reader->GetRescaleSlope() == 0 ? 1.0 : reader->GetRescaleSlope();
  CopyVoxels(path, image, geometry, slope, reader->GetRescaleIntercept(), volume.hu);
  return volume;
}

bool EndsWith(const std::string& text, const std::string& suffix) {
  return text.size() >= suffix.size() &&
         text.compare(text.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// ----------------------------------------------------------------------------------------------
// Writing

std::string MetaHeaderText(const VolumeGeometry& g, const std::string& element_type) {
  std::string text = "ObjectType = Image\nNDims = 3\nBinaryData = True\n";
  text += "BinaryDataByteOrderMSB = False\nCompressedData = False\n";
  text += "TransformMatrix =";
  for (int axis = 0; axis < 3; ++axis) {
    for (int r = 0; r < 3; ++r) {
      text += ' ';
      text += FormatShortest(g.direction(r, axis));
    }
  }
  text += "\nOffset =";
  for (int a = 0; a < 3; ++a) {
    text += ' ';
    text += FormatShortest(g.origin_lps_mm[a]);
  }
  text += "\nCenterOfRotation = 0 0 0\nAnatomicalOrientation = RAI\n";  // ITK's name for LPS
  text += "ElementSpacing =";
  for (int a = 0; a < 3; ++a) {
    text += ' ';
    text += FormatShortest(g.spacing_mm[a]);
  }
  text += "\nDimSize =";
  for (int a = 0; a < 3; ++a) {
    text += ' ';
    text += std::to_string(g.size[a]);
  }
  text += "\nElementType = ";
  text += element_type;
  text += "\nElementDataFile = LOCAL\n";
  return text;
}

template <typename T>
void AppendBytes(std::string& into, const std::vector<T>& values) {
  const std::size_t start = into.size();
  into.resize(start + values.size() * sizeof(T));
  std::memcpy(into.data() + start, values.data(), values.size() * sizeof(T));
}

void RequireWritable(const VolumeGeometry& geometry, std::size_t values, const fs::path& path) {
  const std::string problem = geometry.Problem();
  if (!problem.empty()) throw std::runtime_error(path.string() + ": cannot write: " + problem);
  if (values != geometry.VoxelCount()) {
    throw std::runtime_error(path.string() + ": cannot write: " + std::to_string(values) +
                             " voxel values for a grid of " +
                             std::to_string(geometry.VoxelCount()));
  }
}

}  // namespace

CtVolume ReadCtVolume(const fs::path& path) {
  if (fs::is_directory(path)) return ReadDicomSeries(path);
  const std::string name = Lower(path.filename().string());
  if (EndsWith(name, ".mha") || EndsWith(name, ".mhd")) return ReadMetaImage(path);
  if (EndsWith(name, ".nrrd") || EndsWith(name, ".nhdr")) return ReadNrrd(path);
  if (EndsWith(name, ".nii") || EndsWith(name, ".nii.gz")) return ReadNifti(path);
  if (!fs::exists(path)) Fail(path, "does not exist");
  Fail(path,
       "is not a known volume format (expected a DICOM folder, .mha, .mhd, .nrrd, .nhdr, .nii "
       "or .nii.gz)");
}

void WriteCtVolume(const CtVolume& volume, const fs::path& path) {
  RequireWritable(volume.geometry, volume.hu.size(), path);
  const bool fits_short = std::all_of(volume.hu.begin(), volume.hu.end(), [](float v) {
    return v == std::floor(v) && v >= -32768.0f && v <= 32767.0f;
  });
  std::string text = MetaHeaderText(volume.geometry, fits_short ? "MET_SHORT" : "MET_FLOAT");
  if (fits_short) {
    std::vector<std::int16_t> values(volume.hu.size());
    std::transform(volume.hu.begin(), volume.hu.end(), values.begin(),
                   [](float v) { return static_cast<std::int16_t>(v); });
    AppendBytes(text, values);
  } else {
    AppendBytes(text, volume.hu);
  }
  WriteFileAtomically(path, text, /*keep_previous=*/false);
}

void WriteLabelMap(const LabelMap& labels, const fs::path& path) {
  RequireWritable(labels.geometry, labels.labels.size(), path);
  std::string text = MetaHeaderText(labels.geometry, "MET_UCHAR");
  AppendBytes(text, labels.labels);
  WriteFileAtomically(path, text, /*keep_previous=*/false);
}

LabelMap ReadLabelMap(const fs::path& path) {
  const std::string name = Lower(path.filename().string());
  if (!EndsWith(name, ".mha") && !EndsWith(name, ".mhd")) {
    if (!fs::exists(path)) Fail(path, "does not exist");
    Fail(path, "is not a label map (expected .mha or .mhd)");
  }
  const CtVolume values = ReadMetaImage(path);
  LabelMap labels;
  labels.geometry = values.geometry;
  labels.labels.resize(values.hu.size());
  for (std::size_t n = 0; n < values.hu.size(); ++n) {
    const float v = values.hu[n];
    if (v < 0 || v > 255 || v != std::floor(v)) {
      Fail(path, "voxel " + std::to_string(n) + " holds " + FormatShortest(v) +
                     "; labels are whole numbers 0 to 255");
    }
    labels.labels[n] = static_cast<std::uint8_t>(v);
  }
  return labels;
}

}  // namespace ostnav::preop
