// `lamina register MODE INPUT [--config FILE]`: the registration library from files (JSON in,
// JSON out; formats in components/registration/README.md). The verb supplies the volume loader
// because the registration library must not include the volume component.
#pragma once

#include <ostream>
#include <string>

namespace lamina::verbs {

struct RegisterOptions {
  std::string mode;    // pivot | fiducials | paired | chain
  std::string input;   // JSON, or the volume file or DICOM folder for fiducials
  std::string config;  // fiducials: JSON with block_model_mm and detection options
};

// 0 the JSON on `out`; 2 bad input ("error: <field>: <why>" on `err`); 1 any other failure.
int run_register(const RegisterOptions& options, std::ostream& out, std::ostream& err);

}  // namespace lamina::verbs
