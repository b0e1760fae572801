#pragma once
// Reading CT volumes and writing volumes and label maps, with their geometry (LPS, see
// ct_volume.h).
//
// ReadCtVolume chooses by the path:
//   a folder         a DICOM series (dicom_series.h): one series, uniform slices, else refused
//   .mha / .mhd      MetaImage; Offset, ElementSpacing and TransformMatrix (axis directions, one
//                    axis per three numbers, as ITK writes them) are the LPS geometry
//   .nrrd / .nhdr    NRRD; "space directions" and "space origin" in LPS or RAS
//   .nii / .nii.gz   NIfTI; the sform (else qform) maps to RAS, converted to LPS
// Voxel values are read through VTK's readers (vtkMetaImageReader, vtkNrrdReader,
// vtkNIFTIImageReader); the geometry is read from the header here because VTK 9.1's readers do
// not all carry the direction. Integer voxels of MetaImage/NRRD are taken as HU; NIfTI's
// scl_slope / scl_inter are applied.
//
// Anything that is not a usable volume (missing, empty, truncated, not an image, a geometry that
// is not a grid) throws VolumeFileError naming the file and the reason; command-line tools
// report it as refused input (exit 2).

#include "core/refused_input.h"
#include "preop/ct_volume.h"

#include <filesystem>

namespace ostnav::preop {

class VolumeFileError : public RefusedInput {
 public:
  using RefusedInput::RefusedInput;
};

CtVolume ReadCtVolume(const std::filesystem::path& path);

// MetaImage (.mha, one file, uncompressed) with the full geometry. HU are written as MET_SHORT
// when every value is an integer in [-32768, 32767], else as MET_FLOAT. Throws
// std::runtime_error naming the file if it cannot be written.
void WriteCtVolume(const CtVolume& volume, const std::filesystem::path& path);

// Label maps: MetaImage MET_UCHAR with the CT's geometry.
void WriteLabelMap(const LabelMap& labels, const std::filesystem::path& path);
// Reads a label map (.mha/.mhd); voxel values must be integers in 0..255.
LabelMap ReadLabelMap(const std::filesystem::path& path);

}  // namespace ostnav::preop
