// Virtual force F_v (METHOD §6, Eq. 11-13): how much dense bone surrounds a point, from three
// orthogonal discs of radius R (sagittal, coronal and transverse planes of frame I) sampled on
// the velocity window's gray values. Gray is taken on the voxel grid and thresholded there
// (g > t counts as 1), then interpolated trilinearly at each disc sample, so the same physical
// scene gives the same F_v whatever the volume's voxel axes.
//
// Disc samples: when the voxel axes are the axes of frame I (up to order and sign, the usual
// case), the samples are the voxel-grid offsets inside each disc; then every sample of a point
// shares the same trilinear weights, and F_v at many points is the trilinear interpolation of
// one field computed by shift-and-add over the region they occupy (far cheaper once there are
// more points than a few voxels' worth). For an oblique volume the samples are a square grid of
// physical positions in each plane (step: the smallest spacing) and each is interpolated.
#pragma once

#include <vector>

#include <Eigen/Core>

#include "lamina/imaging/volume.hpp"
#include "lamina/imaging/window.hpp"

namespace lamina::planner {

enum class WeightProfile { Linear, Uniform, Gaussian };
// "linear" (1 - r/R, the paper's), "uniform" (1), "gaussian" (exp(-r^2 / (2 (R/2)^2))).
WeightProfile parse_weight_profile(const std::string& name);
const char* to_string(WeightProfile profile);

struct VirtualForceOptions {
  double radius_mm = 2.5;  // R (paper: 2.5 mm)
  double threshold = 0.5;  // t: gray above t counts as 1
  WeightProfile profile = WeightProfile::Linear;
  imaging::Window window = imaging::window_presets::kVelocity;  // Fig. 9
  double sample_step_mm = 0;  // disc sampling step; <= 0: the volume's smallest spacing
  // Throws core::InvalidArgument naming the field.
  void validate() const;
};

class VirtualForce {
 public:
  VirtualForce(const imaging::Volume& volume, const VirtualForceOptions& options);
  // F_v = S / S_max in [0, 1]; outside the volume the gray is 0 (air).
  double at(const Eigen::Vector3d& p_image_mm) const;
  // For every point, on `threads` threads (0: hardware concurrency). Uses the field when the
  // volume is axis-aligned and the points are many (see above), unless `direct` is set.
  std::vector<double> at(const std::vector<Eigen::Vector3d>& points_image_mm, unsigned threads = 0,
                         bool direct = false) const;
  std::size_t samples_per_point() const { return offsets_index_.size(); }
  bool axis_aligned() const { return axis_aligned_; }

 private:
  struct Region;  // a box of voxels with the thresholded gray, zero outside the volume
  Region gray_region(const Eigen::Vector3i& lo, const Eigen::Vector3i& hi) const;
  double direct_at(const Region& g, const Eigen::Vector3d& p_index) const;

  const imaging::Volume& volume_;
  VirtualForceOptions options_;
  bool axis_aligned_ = false;
  std::vector<Eigen::Vector3d> offsets_index_;  // disc sample offsets in continuous voxel index
  std::vector<Eigen::Vector3i> offsets_voxel_;  // the same, integer, when axis-aligned
  std::vector<float> weights_;
  Eigen::Vector3i reach_ =
      Eigen::Vector3i::Zero();  // largest |offset| per voxel axis (voxels, rounded up)
  double weight_sum_ = 0;       // S_max
};

}  // namespace lamina::planner
