// Reading volumes with their geometry: a DICOM series written here with GDCM (tilted, with a
// rescale intercept, files out of order), MetaImage and NRRD; and the refusals: empty folder,
// mixed series, missing slices, truncated and non-image files.
#include "preop/volume_file.h"

#include <gdcmAttribute.h>
#include <gdcmDataElement.h>
#include <gdcmImage.h>
#include <gdcmImageWriter.h>
#include <gdcmMediaStorage.h>
#include <gdcmTrace.h>

#include <gtest/gtest.h>

#include <vtkImageData.h>
#include <vtkMatrix4x4.h>
#include <vtkNIFTIImageWriter.h>
#include <vtkNew.h>

#include <Eigen/Geometry>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>

namespace ostnav::preop {
namespace {

namespace fs = std::filesystem;
constexpr double kPi = 3.14159265358979323846;

class VolumeFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    folder_ = fs::temp_directory_path() /
              ("ostnav_volume_" +
               std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::remove_all(folder_);
    fs::create_directories(folder_);
  }
  void TearDown() override {
    if (!HasFailure()) fs::remove_all(folder_);
  }

  // The reason a read of `path` is refused, or "" if it reads.
  static std::string Refusal(const fs::path& path) {
    try {
      ReadCtVolume(path);
    } catch (const VolumeFileError& e) {
      return e.what();
    }
    return "";
  }

  fs::path folder_;
};

// The series' geometry: tilted 30 degrees about (2, -1, 1), 0.7 x 0.8 mm pixels, 1.6 mm slices.
struct SeriesGeometry {
  Eigen::Matrix3d direction =
      Eigen::AngleAxisd(30 * kPi / 180, Eigen::Vector3d(2, -1, 1).normalized()).matrix();
  Eigen::Vector3d origin{-120.5, 33.25, -410.0};
  double column_spacing = 0.7, row_spacing = 0.8, slice_spacing = 1.6;
  int columns = 20, rows = 24;
};

// Stored value of voxel (i, j, k); HU = stored + kIntercept.
int Stored(int i, int j, int k) {
  return i + 10 * j + 100 * k;
}
constexpr double kIntercept = -1024;

void WriteSlice(const fs::path& file, const SeriesGeometry& g, int k, const std::string& series) {
  gdcm::Trace::WarningOff();  // GDCM notes each default it fills in on stderr
  gdcm::ImageWriter writer;
  gdcm::Image& image = writer.GetImage();
  image.SetNumberOfDimensions(2);
  image.SetDimension(0, static_cast<unsigned int>(g.columns));
  image.SetDimension(1, static_cast<unsigned int>(g.rows));
  image.SetPixelFormat(gdcm::PixelFormat(gdcm::PixelFormat::INT16));
  image.SetPhotometricInterpretation(gdcm::PhotometricInterpretation::MONOCHROME2);
  const Eigen::Vector3d position = g.origin + k * g.slice_spacing * g.direction.col(2);
  // (SetOrigin(const double*) takes only as many numbers as the image has dimensions: 2.)
  for (unsigned int a = 0; a < 3; ++a) image.SetOrigin(a, position[a]);
  const double cosines[6] = {g.direction(0, 0), g.direction(1, 0), g.direction(2, 0),
                             g.direction(0, 1), g.direction(1, 1), g.direction(2, 1)};
  image.SetDirectionCosines(cosines);
  image.SetSpacing(0, g.column_spacing);
  image.SetSpacing(1, g.row_spacing);
  image.SetIntercept(kIntercept);
  image.SetSlope(1.0);
  std::vector<int16_t> pixels(static_cast<std::size_t>(g.columns * g.rows));
  for (int j = 0; j < g.rows; ++j) {
    for (int i = 0; i < g.columns; ++i)
      pixels[i + g.columns * j] = static_cast<int16_t>(Stored(i, j, k));
  }
  gdcm::DataElement pixel_data(gdcm::Tag(0x7fe0, 0x0010));
  pixel_data.SetByteValue(reinterpret_cast<const char*>(pixels.data()),
                          static_cast<uint32_t>(pixels.size() * 2));
  image.SetDataElement(pixel_data);

  gdcm::DataSet& data = writer.GetFile().GetDataSet();
  const char* ct_storage = gdcm::MediaStorage::GetMSString(gdcm::MediaStorage::CTImageStorage);
  gdcm::DataElement sop_class(gdcm::Tag(0x0008, 0x0016));
  sop_class.SetByteValue(ct_storage, static_cast<uint32_t>(std::strlen(ct_storage)));
  sop_class.SetVR(gdcm::VR::UI);
  data.Replace(sop_class);
  gdcm::Attribute<0x0020, 0x000e> series_uid;
  series_uid.SetValue(series.c_str());
  data.Replace(series_uid.GetAsDataElement());
  gdcm::Attribute<0x0008, 0x0060> modality;
  modality.SetValue("CT");
  data.Replace(modality.GetAsDataElement());
  writer.SetFileName(file.c_str());
  ASSERT_TRUE(writer.Write()) << file;
}

// Writes slices 0..count-1 except `skip`, named so that the file order is not the slice order.
void WriteSeries(const fs::path& folder, const SeriesGeometry& g, int count,
                 const std::string& series = "1.2.826.0.1.3680043.2.1125.1", int skip = -1,
                 const std::string& prefix = "slice") {
  fs::create_directories(folder);
  for (int k = 0; k < count; ++k) {
    if (k == skip) continue;
    WriteSlice(folder / (prefix + std::to_string((k * 7) % count + 100) + ".dcm"), g, k, series);
  }
}

TEST_F(VolumeFileTest, DicomSeriesReadsBackWithItsTiltedGeometryAndHounsfieldUnits) {
  const SeriesGeometry g;
  WriteSeries(folder_ / "ct", g, 16);
  std::ofstream(folder_ / "ct" / "README.txt") << "not a slice\n";  // skipped with a warning
  const CtVolume ct = ReadCtVolume(folder_ / "ct");
  EXPECT_EQ(ct.geometry.size, Eigen::Vector3i(20, 24, 16));
  EXPECT_NEAR(ct.geometry.spacing_mm.x(), 0.7, 1e-6);
  EXPECT_NEAR(ct.geometry.spacing_mm.y(), 0.8, 1e-6);
  EXPECT_NEAR(ct.geometry.spacing_mm.z(), 1.6, 1e-5);
  EXPECT_LT((ct.geometry.direction - g.direction).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_LT((ct.geometry.origin_lps_mm - g.origin).norm(), 1e-4);
  // Voxel (i, j, k) holds its slice's value in HU, and lies where DICOM says, in LPS.
  for (int k : {0, 7, 15}) {
    for (int j : {0, 11, 23}) {
      for (int i : {0, 5, 19}) {
        EXPECT_EQ(ct.At(i, j, k), Stored(i, j, k) + kIntercept) << i << " " << j << " " << k;
        const Eigen::Vector3d expected = g.origin + i * g.column_spacing * g.direction.col(0) +
                                         j * g.row_spacing * g.direction.col(1) +
                                         k * g.slice_spacing * g.direction.col(2);
        EXPECT_LT((ct.geometry.IndexToLps(Eigen::Vector3d(i, j, k)) - expected).norm(), 1e-4);
      }
    }
  }
}

TEST_F(VolumeFileTest, DicomFolderProblemsAreRefusedWithTheReason) {
  const SeriesGeometry g;
  fs::create_directories(folder_ / "empty");
  EXPECT_NE(Refusal(folder_ / "empty").find("holds no files"), std::string::npos);

  fs::create_directories(folder_ / "text");
  std::ofstream(folder_ / "text" / "notes.txt") << "hello\n";
  EXPECT_NE(Refusal(folder_ / "text").find("no DICOM images"), std::string::npos);

  WriteSeries(folder_ / "missing", g, 12, "1.2.3.4", /*skip=*/6);
  const std::string missing = Refusal(folder_ / "missing");
  EXPECT_NE(missing.find("missing slices: 1 between"), std::string::npos) << missing;

  WriteSeries(folder_ / "mixed", g, 6, "1.2.3.4");
  WriteSeries(folder_ / "mixed", g, 6, "1.2.3.5", -1, "other");
  const std::string mixed = Refusal(folder_ / "mixed");
  EXPECT_NE(mixed.find("holds 2 series"), std::string::npos) << mixed;
  EXPECT_NE(mixed.find("1.2.3.5: 6 files"), std::string::npos) << mixed;

  // A truncated slice: the series now misses it (or the slice itself is refused).
  WriteSeries(folder_ / "truncated", g, 8, "1.2.3.4");
  const fs::path victim = folder_ / "truncated" / "slice103.dcm";
  ASSERT_TRUE(fs::exists(victim));
  fs::resize_file(victim, fs::file_size(victim) / 2);
  EXPECT_NE(Refusal(folder_ / "truncated"), "");
}

TEST_F(VolumeFileTest, MetaImageKeepsTheFullGeometryAndTheValues) {
  CtVolume ct;
  ct.geometry.size = {7, 5, 4};
  ct.geometry.spacing_mm = {0.6, 0.75, 2.5};
  ct.geometry.origin_lps_mm = {10.5, -20.25, 300};
  ct.geometry.direction = Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 1, 0).normalized()).matrix();
  for (std::size_t n = 0; n < ct.geometry.VoxelCount(); ++n) ct.hu.push_back(float(n) - 70.f);
  WriteCtVolume(ct, folder_ / "ct.mha");
  const CtVolume back = ReadCtVolume(folder_ / "ct.mha");
  EXPECT_EQ(back.geometry.size, ct.geometry.size);
  EXPECT_TRUE(back.geometry.spacing_mm.isApprox(ct.geometry.spacing_mm, 1e-12));
  EXPECT_TRUE(back.geometry.origin_lps_mm.isApprox(ct.geometry.origin_lps_mm, 1e-12));
  EXPECT_TRUE(back.geometry.direction.isApprox(ct.geometry.direction, 1e-12));
  EXPECT_EQ(back.hu, ct.hu);  // no flip of rows or slices by the reader

  ct.hu[3] = 0.25f;  // not an integer: written as MET_FLOAT
  WriteCtVolume(ct, folder_ / "float.mha");
  EXPECT_EQ(ReadCtVolume(folder_ / "float.mha").hu, ct.hu);

  LabelMap labels;
  labels.geometry = ct.geometry;
  labels.labels.assign(ct.geometry.VoxelCount(), 0);
  labels.labels[5] = 3;
  WriteLabelMap(labels, folder_ / "labels.mha");
  const LabelMap labels_back = ReadLabelMap(folder_ / "labels.mha");
  EXPECT_EQ(labels_back.labels, labels.labels);
  EXPECT_TRUE(labels_back.geometry.direction.isApprox(ct.geometry.direction, 1e-12));
}

TEST_F(VolumeFileTest, NrrdInRasIsConvertedToLps) {
  // 3 x 2 x 2 shorts; axis i along RAS x (= LPS -x), spacing 0.5, 1, 2.
  const fs::path path = folder_ / "ct.nrrd";
  {
    std::ofstream out(path, std::ios::binary);
    out << "NRRD0004\ntype: short\ndimension: 3\nspace: right-anterior-superior\n"
           "sizes: 3 2 2\nspace directions: (0.5,0,0) (0,1,0) (0,0,2)\n"
           "space origin: (10,20,30)\nendian: little\nencoding: raw\n\n";
    for (int16_t v = 0; v < 12; ++v) out.write(reinterpret_cast<const char*>(&v), 2);
  }
  const CtVolume ct = ReadCtVolume(path);
  EXPECT_EQ(ct.geometry.size, Eigen::Vector3i(3, 2, 2));
  EXPECT_TRUE(ct.geometry.spacing_mm.isApprox(Eigen::Vector3d(0.5, 1, 2)));
  EXPECT_TRUE(ct.geometry.origin_lps_mm.isApprox(Eigen::Vector3d(-10, -20, 30)));
  EXPECT_TRUE(
      ct.geometry.IndexToLps(Eigen::Vector3d(2, 1, 1)).isApprox(Eigen::Vector3d(-11, -21, 32)));
  EXPECT_EQ(ct.At(2, 1, 1), 11.f);
}

TEST_F(VolumeFileTest, NiftiQformInRasIsConvertedToLpsAndRescaled) {
  vtkNew<vtkImageData> image;
  image->SetDimensions(4, 3, 2);
  image->SetSpacing(0.5, 1, 2);
  image->AllocateScalars(VTK_SHORT, 1);
  for (int n = 0; n < 24; ++n) static_cast<int16_t*>(image->GetScalarPointer())[n] = int16_t(n);
  // Qform: 90 degrees about z, then (10, 20, 30) mm, in RAS.
  vtkNew<vtkMatrix4x4> qform;
  qform->Zero();
  qform->SetElement(0, 1, -1);
  qform->SetElement(1, 0, 1);
  qform->SetElement(2, 2, 1);
  qform->SetElement(0, 3, 10);
  qform->SetElement(1, 3, 20);
  qform->SetElement(2, 3, 30);
  qform->SetElement(3, 3, 1);
  vtkNew<vtkNIFTIImageWriter> writer;
  writer->SetInputData(image);
  writer->SetQFormMatrix(qform);
  writer->SetRescaleSlope(2);
  writer->SetRescaleIntercept(-1000);
  const fs::path path = folder_ / "ct.nii";
  writer->SetFileName(path.c_str());
  writer->Write();

  const CtVolume ct = ReadCtVolume(path);
  EXPECT_EQ(ct.geometry.size, Eigen::Vector3i(4, 3, 2));
  // Voxel (3, 2, 1): data (1.5, 2, 2) -> RAS (10 - 2, 20 + 1.5, 30 + 2) -> LPS (-8, -21.5, 32).
  EXPECT_TRUE(
      ct.geometry.IndexToLps(Eigen::Vector3d(3, 2, 1)).isApprox(Eigen::Vector3d(-8, -21.5, 32)))
      << ct.geometry.IndexToLps(Eigen::Vector3d(3, 2, 1)).transpose();
  EXPECT_EQ(ct.At(3, 2, 1), 2.f * 23 - 1000);
}

TEST_F(VolumeFileTest, BadFilesAreRefusedWithTheReason) {
  CtVolume ct;
  ct.geometry.size = {16, 16, 16};
  ct.hu.assign(ct.geometry.VoxelCount(), 5.f);
  WriteCtVolume(ct, folder_ / "whole.mha");
  const std::uintmax_t size = fs::file_size(folder_ / "whole.mha");
  fs::copy_file(folder_ / "whole.mha", folder_ / "cut.mha");
  fs::resize_file(folder_ / "cut.mha", size - 100);
  EXPECT_NE(Refusal(folder_ / "cut.mha").find("truncated"), std::string::npos)
      << Refusal(folder_ / "cut.mha");

  std::ofstream(folder_ / "text.mha") << "this is not an image\n";
  EXPECT_NE(Refusal(folder_ / "text.mha").find("not a MetaImage"), std::string::npos);
  std::ofstream(folder_ / "empty.mha");
  EXPECT_NE(Refusal(folder_ / "empty.mha").find("is empty"), std::string::npos);
  std::ofstream(folder_ / "notes.txt") << "x\n";
  EXPECT_NE(Refusal(folder_ / "notes.txt").find("not a known volume format"), std::string::npos);
  EXPECT_NE(Refusal(folder_ / "nothing.mha").find("does not exist"), std::string::npos);
  std::ofstream(folder_ / "bad.nrrd") << "P6 not nrrd\n";
  EXPECT_NE(Refusal(folder_ / "bad.nrrd").find("not a NRRD"), std::string::npos);
  std::ofstream(folder_ / "bad.nii") << std::string(400, 'x');
  EXPECT_NE(Refusal(folder_ / "bad.nii"), "");
}

}  // namespace
}  // namespace ostnav::preop
