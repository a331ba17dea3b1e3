// A walk over a DICOM file's data element headers, before GDCM reads it: GDCM allocates each
// value at the length its header declares, so one corrupt length in a 2 KB file made it ask for
// gigabytes (found by fuzz_volume_header). Every defined length must fit in what is left of the
// file. No ITK, no GDCM.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

namespace lamina::volume::detail {

// What the walk read on the way, from the top-level data set (not from nested sequences).
struct DicomSliceFacts {
  std::string file;
  std::string series_uid;                            // (0020,000E), trailing NUL/space removed
  std::optional<std::array<double, 3>> position;     // (0020,0032) Image Position (Patient), mm
  std::optional<std::array<double, 6>> orientation;  // (0020,0037) Image Orientation (Patient)
};

// Throws VolumeError "'file': ..." naming the element and its byte offset when a declared length
// runs past the end of the file, and for the other malformations GDCM aborts on (see the .cpp).
// Files with the deflated transfer syntax are not walked (their facts are empty).
DicomSliceFacts check_dicom_element_lengths(const std::string& file);

// The slices of one series (series UID) that share a position along the slice
// normal are refused, as are slices without a position in a series of several files: GDCM then
// orders the files by instance number with a comparison that reads uninitialised values, and
// std::sort ran off the end of the list (a crash found by fuzz_volume_dicom). A volume needs
// one slice per position anyway. Throws VolumeError "'folder': ..." naming both files.
void check_dicom_slice_positions(const std::string& folder,
                                 const std::vector<DicomSliceFacts>& slices);

}  // namespace lamina::volume::detail
