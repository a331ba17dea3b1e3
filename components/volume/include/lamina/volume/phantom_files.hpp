// Writing the phantom to disk: volume (NRRD or NIfTI), ground_truth.json and box.json, so
// that every command can run on the embedded default with no hand-made input.
#pragma once

#include <string>

#include "lamina/imaging/phantom.hpp"

namespace lamina::volume {

// The phantom itself is imaging's; these names keep the volume component's commands and
// tests reading as before.
using imaging::generate_phantom;
using imaging::parse_spacing_mm;
using imaging::PhantomIntensities;
using imaging::PhantomModel;
using imaging::PhantomOptions;
using imaging::Region;
using imaging::rotation_about_axis;
using imaging::to_string;

enum class PhantomFormat { kNrrd, kNiftiGz };

struct PhantomFiles {
  std::string volume_path;        // phantom.nrrd or phantom.nii.gz
  std::string ground_truth_path;  // ground_truth.json
  std::string box_path;           // box.json (docs/BOX_FORMAT.md)
};

// Creates out_dir if needed and writes the three files. Throws VolumeError / invalid_argument.
PhantomFiles write_phantom(const PhantomOptions& options, const std::string& out_dir,
                           PhantomFormat format = PhantomFormat::kNrrd);

}  // namespace lamina::volume
