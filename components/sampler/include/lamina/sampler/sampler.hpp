// Discrete expression of the lamina (METHOD §3): lights on the box's upper (+z) and lower (-z)
// faces cast rays into the box along -z_box and +z_box; the first rise through the isovalue on
// the filtered volume's continuous field is the upper surface point Q_m[i] or the lower surface
// point Q_n[i] of cell i. Cells whose rays find nothing are explicit misses.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lamina/imaging/bounding_box.hpp"
#include "lamina/imaging/volume.hpp"
#include "lamina/imaging/window.hpp"
#include "lamina/sampler/light_grid.hpp"
#include "lamina/sampler/ray_cast.hpp"

namespace lamina::sampler {

struct SamplerOptions {
  std::uint32_t max_points = 48;  // N, the surgeon's maximum point count (paper: 48)
  imaging::Window window = imaging::window_presets::kReconstruction;
  double isoline_gray = imaging::window_presets::kReconstructionIsolineGray;
  RayCastOptions ray;
  // The filtered ROI holds the fill value outside the box, and the 3x3x3 median erodes the
  // first voxel inside the wall, so a ray running along a box wall misses bone that is there.
  // Lights are kept this far inside the walls; negative: two of the volume's largest voxel
  // spacings (the wall may fall anywhere between voxel centres, and the eroded voxel is one).
  double edge_inset_mm = -1.0;
  unsigned threads = 0;  // 0: hardware concurrency; rays are independent
};

struct SurfaceHit {
  RayOutcome outcome = RayOutcome::NoCrossing;
  Eigen::Vector3d p_image_mm = Eigen::Vector3d::Zero();
  bool hit() const { return outcome == RayOutcome::Hit; }
};

struct CellSample {
  std::uint32_t row = 0;
  std::uint32_t col = 0;
  Eigen::Vector3d upper_light_image_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d lower_light_image_mm = Eigen::Vector3d::Zero();
  SurfaceHit upper;  // Q_m[i]: first crossing from the upper face going -z_box
  SurfaceHit lower;  // Q_n[i]: first crossing from the lower face going +z_box
};

struct SurfaceSamples {
  std::string box_id;
  std::uint32_t rows = 0;
  std::uint32_t cols = 0;
  double isovalue = 0.0;                                    // intensity units
  Eigen::Vector3d up_direction = Eigen::Vector3d::UnitZ();  // N_d: unit box +z in frame I
  std::vector<CellSample> cells;                            // row-major
  double compute_ms = 0.0;
  std::size_t hits_upper() const;
  std::size_t hits_lower() const;
};

// Throws core::InvalidArgument for a bad box (BoundingBox::validate), N < 4, a degenerate
// face, a bad window, or a box that does not overlap the volume at all.
SurfaceSamples sample_surfaces(const imaging::Volume& filtered, const imaging::BoundingBox& box,
                               const SamplerOptions& options = {});

// pairs.json: the samples with their geometry, readable by `lamina plan` and by people.
std::string samples_to_json(const SurfaceSamples& samples);

}  // namespace lamina::sampler
