// The volume component's command-line verbs as plain functions, so that the `lamina` CLI11
// executable (wired by the integrator) and the tests call the same code:
//   lamina info <path>            JSON geometry, intensity range and checksum of a volume
//   lamina phantom <out_dir> ...  write the analytic phantom, ground_truth.json and box.json
// Both return 0 on success; on bad input they print one line "error: ..." to err and return 1.
// Progress of long loads goes to err only when err is std::cerr and stderr is a terminal.
#pragma once

#include "lamina/volume/phantom_files.hpp"

#include <ostream>
#include <string>

namespace lamina::volume {

int run_info_command(const std::string& path, std::ostream& out, std::ostream& err,
                     const std::string& dicom_series_uid = "");

int run_phantom_command(const PhantomOptions& options, const std::string& out_dir,
                        std::ostream& out, std::ostream& err,
                        PhantomFormat format = PhantomFormat::kNrrd);

}  // namespace lamina::volume
