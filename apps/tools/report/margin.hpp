// The achieved margin after grinding (issue 11): the bone left above the lower lamina surface,
// at many positions under the plan, from the volume before and the volume after.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "lamina/core/errors.hpp"
#include "lamina/imaging/bounding_box.hpp"
#include "lamina/imaging/phantom.hpp"
#include "lamina/imaging/volume.hpp"

namespace lamina::tools {

struct MarginOptions {
  double step_mm = 0.25;          // lateral spacing of the measurement positions
  double bone_isovalue_hu = 840;  // the lower surface in the volume before (the sampler's isoline)
  double air_hu = -500;           // removed bone is air (-1000 HU) in the volume after
  double march_mm = 0.02;         // ray step before bisection
  // Only positions inside this rectangle of box coordinates (the cut waypoints' extent) count.
  double x0 = -1e9, x1 = 1e9, y0 = -1e9, y1 = 1e9;
};

struct MarginSample {
  double x_box = 0, y_box = 0;
  bool measured = false;       // lower surface found and bone removed above it
  double margin_mm = 0;        // top of the remaining bone - lower surface (before), along N_d
  double margin_truth_mm = 0;  // same against the phantom's analytic lower surface (if given)
};

struct MarginResult {
  std::vector<MarginSample> samples;
  int nx = 0, ny = 0;
  std::size_t measured = 0;
  double mean = 0, stddev = 0, min = 0, max = 0, p05 = 0, p95 = 0;
  double truth_mean = 0, truth_stddev = 0;  // against the analytic surface, phantom only
};

// Limits the measurement to the extent, in box coordinates, of these points (the plan's cut
// waypoints, frame I). Throws core::InvalidArgument when there are none.
void limit_to_points(MarginOptions& options, const imaging::BoundingBox& box,
                     const std::vector<Eigen::Vector3d>& points_image_mm);

MarginResult measure_margin(const imaging::Volume& before, const imaging::Volume& after,
                            const imaging::BoundingBox& box, const MarginOptions& options,
                            const imaging::PhantomModel* truth);

// Map of the margin over the box footprint (colour: target - 0.5 .. target + 0.5 mm).
void save_margin_picture(const MarginResult& r, double target_mm, const std::string& png_path);

}  // namespace lamina::tools
