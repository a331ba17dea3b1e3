// Paired-point rigid registration (METHOD §4, Eq. 7-8) and the checks that refuse point sets
// that cannot determine a rigid transform.
//
// The paper optimises Eq. 7-8 with ICP although the correspondences are known (ball k in the
// image is ball k of the block). With known correspondences the least-squares optimum has a
// closed form (Arun, Huang & Blostein 1987; Umeyama 1991): the SVD of the cross-covariance of
// the centred sets, with the sign of the last singular vector flipped when the best orthogonal
// matrix would be a reflection. We use that; ICP (icp.hpp) is only for unknown correspondences.
//
// Conventions (METHOD.md): T_AB maps coordinates in frame B into frame A; millimetres.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <string>
#include <vector>

namespace lamina::registration {

using Points = std::vector<Eigen::Vector3d>;

// Geometry a point set must have to fix a rigid transform.
struct PointSetLimits {
  // Two points closer than this are one point measured twice (a 1 mm steel ball localised
  // twice, a probe touched twice at the same spot): they add no geometry. 0.1 mm is well below
  // any useful fiducial spacing and well above a localisation error's effect on two distinct
  // fiducials a few mm apart.
  double min_separation_mm = 0.1;
  // Near-collinear sets leave the rotation about their line undetermined. Measured as
  // s2 / s1, the second over the largest singular value of the centred points (s_k is the
  // RMS-scaled spread along principal axis k): below 0.05 the points stray from their
  // best-fit line by less than 5 % of their extent along it, so the rotation error about that
  // line is ~20x the FLE over the extent; the predicted TRE would be poor anyway, and the
  // exact collinear case (0) is singular. Coplanar sets (s3 = 0) are fine in 3-D.
  double min_singular_ratio = 0.05;
};

// Throws RegistrationError naming `field` for: fewer than 3 points, a non-finite coordinate,
// coincident points, or a near-collinear configuration (see PointSetLimits).
void check_point_set(const Points& points, const std::string& field,
                     const PointSetLimits& limits = {});

// Singular values (descending) of the centred point matrix divided by sqrt(n): the RMS spread
// of the points along their principal axes, in mm.
Eigen::Vector3d principal_spread_mm(const Points& points);

struct PairedRegistration {
  Eigen::Isometry3d T_target_source = Eigen::Isometry3d::Identity();
  std::vector<double> residuals_mm;  // |T * source_k - target_k|, per pair
  double fre_mm = 0.0;               // RMS of residuals_mm
};

// Least-squares rigid transform taking `source` onto `target` (pairs by index). Both sets are
// checked with check_point_set (fields "source_points_mm", "target_points_mm" unless named);
// sizes must match. The rotation is always proper (det = +1): for a mirrored target the best
// rotation is returned, and its FRE shows the mismatch.
PairedRegistration register_paired_points(const Points& source, const Points& target,
                                          const PointSetLimits& limits = {},
                                          const std::string& source_field = "source_points_mm",
                                          const std::string& target_field = "target_points_mm");

// The closed-form fit without any input checks, for inner loops that have already checked
// the sets (the fiducial matcher tries many permutations of one checked set).
Eigen::Isometry3d fit_rigid_unchecked(const Points& source, const Points& target);

Points transform_points(const Eigen::Isometry3d& T_target_source, const Points& source);

// Residuals and their RMS for a given transform.
std::vector<double> residuals_mm(const Eigen::Isometry3d& T_target_source, const Points& source,
                                 const Points& target);
double rms(const std::vector<double>& values);

}  // namespace lamina::registration
