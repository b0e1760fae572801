#pragma once
// A CT from a folder of DICOM slices (one file per slice), read with GDCM (Debian's libgdcm,
// which VTK's own DICOM reader lacks: VTK 9.1's vtkDICOMImageReader neither reports mixed series
// nor applies per-slice rescale, and keeps only the first slice's orientation).
//
// The geometry is DICOM's own, LPS: ImageOrientationPatient gives the row and column directions
// (index axes i and j), ImagePositionPatient the centre of each slice's first voxel, PixelSpacing
// the in-plane spacing. Slices are sorted along the normal (row x column), so axis k is the
// normal and the direction matrix is a proper rotation; the slice spacing is measured from the
// positions (SliceThickness is not a spacing). Rescale slope and intercept are applied per slice:
// voxels are Hounsfield units.
//
// Refused (VolumeFileError, naming the folder and what is wrong, never silently resampled):
// an empty folder or one without DICOM images; more than one series (each listed with its number
// of files); slices that differ in size, orientation or pixel spacing; two slices at one
// position; a gap that is a multiple of the spacing (missing slices, named by the files around
// the gap); any other non-uniform spacing (more than 1 % or 0.01 mm from the median); slices not
// stacked along their normal (gantry tilt); multi-frame files; colour images. Files in the folder
// that are not DICOM images (a README, a DICOMDIR) are skipped with a warning.

#include "preop/ct_volume.h"
#include "preop/volume_file.h"

#include <filesystem>

namespace ostnav::preop {

CtVolume ReadDicomSeries(const std::filesystem::path& folder);

}  // namespace ostnav::preop
