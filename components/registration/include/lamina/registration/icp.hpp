// Rigid ICP for point sets WITHOUT known correspondences (e.g. probe points digitised on a
// surface). With known pairs use register_paired_points (closed form, rigid.hpp): ICP only
// approximates that optimum and can stop in a local minimum. PCL stays inside src/icp_pcl.cpp
// (its headers are heavy); this header is Eigen only.
// Defaults follow the paper's Table 2: at most 300 iterations, 1e-5 mm stopping distance.
#pragma once

#include <Eigen/Geometry>

#include "lamina/registration/rigid.hpp"

namespace lamina::registration {

struct IcpOptions {
  int max_iterations = 300;
  double euclidean_fitness_epsilon_mm2 = 1e-5;  // stop when the mean squared error changes by less
  double transformation_epsilon = 1e-12;        // stop when the transform changes by less (squared)
  double max_correspondence_distance_mm = 10.0;  // pairs further apart than this are ignored
};

struct IcpResult {
  Eigen::Isometry3d T_target_source = Eigen::Isometry3d::Identity();
  bool converged = false;
  double rms_closest_point_mm =
      0.0;  // RMS distance of transformed source points to their closest target point
};

// Throws RegistrationError for degenerate or non-finite sets ("source_points_mm",
// "target_points_mm"), a non-finite initial guess ("initial"), or when ICP does not converge.
IcpResult icp_register(const Points& source_points, const Points& target_points,
                       const Eigen::Isometry3d& initial_T_target_source,
                       const IcpOptions& options = {});

}  // namespace lamina::registration
