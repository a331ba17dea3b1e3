// `lamina register MODE INPUT`: the registration library from files, JSON in, JSON out, as a
// plain function so that the `lamina` executable and the tests run the same code. Modes:
//   pivot      INPUT = poses JSON            -> tool calibration JSON (both methods compared)
//   fiducials  INPUT = volume file or folder -> ball centres in frame I, matched to the block
//              (config: optional JSON with "block_model_mm" and detection options)
//   paired     INPUT = two point sets JSON   -> transform, residuals, FRE, predicted TRE
//   chain      INPUT = T_robot_tracker and T_tracker_image JSON -> T_robot_image
// Formats: components/registration/README.md, examples in components/registration/examples/.
// Returns 0 on success with the JSON on `out`; on bad input (unreadable or malformed JSON, a
// missing field, NaN, too few or degenerate points, refused poses) one line
// "error: <field>: <why>" on `err` and 2; 1 for any other failure.
#pragma once

#include <functional>
#include <ostream>
#include <string>

#include "lamina/imaging/volume.hpp"

namespace lamina::registration {

// Loading volumes belongs to the volume component, which this library must not include; the
// application passes its loader in.
using VolumeLoader = std::function<imaging::Volume(const std::string& path)>;

struct RegisterCommand {
  std::string mode;          // pivot | fiducials | paired | chain
  std::string input;         // JSON file, or the volume (file or DICOM folder) for fiducials
  std::string config;        // fiducials only: optional JSON with the block model and options
  VolumeLoader load_volume;  // fiducials only
};

int run_register_command(const RegisterCommand& command, std::ostream& out, std::ostream& err);

}  // namespace lamina::registration
