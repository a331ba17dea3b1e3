// First crossing of an isovalue along a ray through the continuous trilinear field of a volume
// (METHOD §3, "do better" than the paper's hollow-mesh BSP test): march in continuous voxel
// index space, then bisect to sub-voxel precision. A ray that finds no crossing is a miss.
#pragma once

#include <optional>

#include <Eigen/Core>

#include "lamina/imaging/volume.hpp"

namespace lamina::sampler {

struct RayCastOptions {
  double step_voxels = 0.5;    // march step in voxels (of the smallest spacing)
  double tolerance_mm = 1e-4;  // refinement stops below this bracket length
};

enum class RayOutcome { Hit, NoCrossing, StartsInside, LeavesVolume };

struct RayHit {
  RayOutcome outcome = RayOutcome::NoCrossing;
  Eigen::Vector3d p_image_mm = Eigen::Vector3d::Zero();  // valid when outcome == Hit
  double distance_mm = 0.0;                              // from the ray start
};

const char* to_string(RayOutcome outcome);

// Casts from p_start_image_mm along unit direction for length_mm. A hit is where the field
// first rises through `isovalue` (below before, at or above after: entering bone). A ray whose
// start is already at or above the isovalue is StartsInside: it never entered, so it reports
// nothing rather than inventing the face as a surface point.
RayHit first_crossing(const imaging::Volume& volume, const Eigen::Vector3d& p_start_image_mm,
                      const Eigen::Vector3d& direction_image, double length_mm, double isovalue,
                      const RayCastOptions& options = {});

// Trilinear interpolation at a continuous voxel index; nullopt outside [0, n-1] on any axis.
// The same field as Volume::sample_trilinear, in index space so a ray is transformed once.
std::optional<double> trilinear_at_index(const imaging::Volume& volume,
                                         const Eigen::Vector3d& index);

}  // namespace lamina::sampler
