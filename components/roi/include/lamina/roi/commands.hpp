// `lamina roi VOLUME --box BOX.json --out MESH` as a plain function, so that the CLI and the
// tests run the same code: load the volume and the box (docs/BOX_FORMAT.md), run Algorithm 1,
// write the mesh (.stl, .ply or .vtp, by extension) and print a JSON summary on `out`:
//   {"mesh", "box_id", "triangles", "vertices", "area_mm2", "isovalue", "fill_value",
//    "in_box_voxels", "roi_dims", "roi_offset_voxels", "median_isa",
//    "timings_ms": {"crop_fill", "median", "isosurface", "total"},
//    "bounds_mm": {"min": [x, y, z], "max": [x, y, z]}}   (frame I, LPS mm)
// Returns 0 on success; 2 with one line "error: ..." on `err` for bad input (unreadable volume
// or box, invalid box, box outside the volume, unknown mesh extension, bad window/isoline, no
// surface at the isovalue inside the box); 1 when the mesh cannot be written.
#pragma once

#include <functional>
#include <ostream>
#include <string>

#include "lamina/imaging/volume.hpp"
#include "lamina/roi/roi.hpp"

namespace lamina::roi {

// Components do not include one another (ARCHITECTURE.md), so the roi library cannot call the
// volume component's loader itself: the application passes lamina::volume::load_volume in.
// A loader throws (any std::exception) with a one-line reason when the file is bad.
using VolumeLoader = std::function<imaging::Volume(const std::string& path)>;

int run_roi_command(const std::string& volume_path, const std::string& box_path,
                    const std::string& out_path, const RoiOptions& options, std::ostream& out,
                    std::ostream& err, const VolumeLoader& load_volume);

}  // namespace lamina::roi
