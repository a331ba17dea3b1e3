// Reading and writing CT volumes from and to disk: DICOM series (a folder), NIfTI (.nii,
// .nii.gz), NRRD (.nrrd, .nhdr) and MetaImage (.mha, .mhd), with origin, spacing and direction
// honoured (METHOD.md §1). Everything is converted to the int16 imaging::Volume; nothing in this
// header exposes ITK, which is confined to one translation unit (src/itk_io.cpp) because its
// headers are heavy to compile.
//
// Every failure is a VolumeError whose message is one line naming the path and what is wrong, so
// a command line can print it as is. Nothing here aborts or hangs on bad input.
#pragma once

#include "lamina/imaging/volume.hpp"
#include "lamina/volume/volume_io_types.hpp"

#include <string>
#include <vector>

namespace lamina::volume {

// Loads a volume from a file or a DICOM folder. Pixel types: any scalar integer type and float
// or double; values are rounded to the nearest integer and clamped to the int16 range, and any
// value that had to be rounded or clamped is reported through options.warning (and in the
// report). Multi-component pixels (RGB, vector, complex, tensor) are refused.
imaging::Volume load_volume(const std::string& path, const ProgressFn& progress = {});
imaging::Volume load_volume(const std::string& path, const LoadOptions& options,
                            LoadReport* report = nullptr);

// Series identifiers found in a DICOM folder (empty if none). Throws VolumeError if the folder
// is missing.
std::vector<std::string> list_dicom_series(const std::string& folder);

// Format from a file name: .nrrd/.nhdr, .nii, .nii.gz, .mha/.mhd; a directory means DICOM.
// Throws VolumeError naming the path for anything else.
VolumeFormat format_from_path(const std::string& path);

// Writes .nrrd, .nhdr, .nii, .nii.gz, .mha or .mhd (chosen by extension), int16 voxels.
// NRRD and MetaImage keep origin/spacing/direction to full double precision; NIfTI stores
// them as float32, so they come back to ~1e-6 relative.
void save_volume(const imaging::Volume& volume, const std::string& path);

// Writes one single-frame DICOM file per k-slice (CT image storage, int16) into folder (created
// if needed), with ImagePositionPatient / ImageOrientationPatient from the volume's geometry.
// DICOM derives the slice normal as row x column, so a left-handed direction comes back
// right-handed with the slice order reversed (same voxels in physical space). Positions are
// stored as DICOM decimal strings (16 characters), i.e. to about 1e-6 mm.
void save_dicom_series(const imaging::Volume& volume, const std::string& folder,
                       const DicomSeriesWriteOptions& options = {});

}  // namespace lamina::volume
