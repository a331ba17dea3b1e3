// A walk over a DICOM file's data element headers, before GDCM reads it: GDCM allocates each
// value at the length its header declares, so one corrupt length in a 2 KB file made it ask for
// gigabytes (found by fuzz_volume_header). Every defined length must fit in what is left of the
// file. No ITK, no GDCM.
#pragma once

#include <string>

namespace lamina::volume::detail {

// Throws VolumeError "'file': ..." naming the element and its byte offset when a declared length
// runs past the end of the file. Files with the deflated transfer syntax are not walked.
void check_dicom_element_lengths(const std::string& file);

}  // namespace lamina::volume::detail
