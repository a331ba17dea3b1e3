// `lamina info PATH`: a volume's geometry, intensity range and checksum as JSON (the volume
// library's run_info_command).
#pragma once

#include <ostream>
#include <string>

namespace lamina::verbs {

struct InfoOptions {
  std::string path;        // NIfTI, NRRD, MetaImage file or DICOM folder
  std::string series_uid;  // DICOM series, for a folder with several
};

// 0 printed; 2 any failure (every failure of `info` is bad input), named on `err`.
int run_info(const InfoOptions& options, std::ostream& out, std::ostream& err);

}  // namespace lamina::verbs
