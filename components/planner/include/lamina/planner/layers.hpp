// Intermediate interpolation (METHOD §5, Eq. 10, Algorithm 2): the layers between the upper
// surface US and the margin-lifted floor NLS, their serpentine order, and blend radii.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

#include "lamina/planner/surface_grid.hpp"

namespace lamina::planner {

// Rounding allowance for "at or above the floor" (mm): a point on NLS computes to +-1e-12.
inline constexpr double kFloorTolerance_mm = 1e-6;
inline constexpr std::uint32_t kNoCell = std::numeric_limits<std::uint32_t>::max();

enum class WaypointKind : std::uint8_t {
  Cut,      // on layer k of a pair that is cut
  Transit,  // over a pair too thin to cut: held at its floor NLS, where there is no bone
  Retract,  // lifted to the safe height to cross cells without surface pairs
};
const char* to_string(WaypointKind kind);

// One bit-tip position G (frame I) with everything later stages fill in.
struct PlannedWaypoint {
  Eigen::Vector3d tip_image_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d tip_robot_mm = Eigen::Vector3d::Zero();  // set once a registration is applied
  std::uint32_t layer = 0;                                 // 0 = contact layer (on US)
  std::uint32_t cell = kNoCell;  // grid cell (of the planning grid), kNoCell for retracts
  WaypointKind kind = WaypointKind::Cut;
  double cut_depth_mm = 0;  // delta_y: the pair's layer step (0 for transit and retract)
  double floor_clearance_mm = 0;
  double virtual_force = 0;  // F_v
  double phi = 1;            // Eq. 16
  double speed_mm_s = 0;
  double blend_radius_mm = 0;
};

struct LayerOptions {
  double margin_mm = 1.0;           // M
  double layer_thickness_mm = 0.5;  // d, <= r_b
  double burr_radius_mm = 1.5;      // r_b (ball-end bit)
  double blend_max_mm = 0.5;        // upper bound of any blend radius
  double blend_fraction = 0.45;     // of the shorter adjacent segment (UR skips overlapping blends)
  double retract_clearance_mm = 3.0;  // safe height above the highest upper surface point
  // The path keeps this far above NLS (the last layer and transit points lie here, not on NLS):
  // room for the arm's tracking error and for the safety monitor's own floor model (nearest
  // segment, not bilinear), which differ from the plan by a few hundredths of a millimetre
  // around blended corners on a curved floor. Verification still checks against NLS itself.
  double floor_allowance_mm = 0.05;
  // Throws core::InvalidArgument naming the field: M < 0, d <= 0, r_b <= 0, d > r_b (the
  // velocity law's phi = 1 - d / r_b would leave [0, 1]), a blend fraction outside (0, 0.5).
  void validate() const;
};

struct LayeredPath {
  std::uint32_t layer_count = 0;    // n_c (Eq. 10)
  double max_pair_distance_mm = 0;  // D
  std::uint32_t cut_pairs = 0;
  std::uint32_t thin_pairs = 0;       // usable but already at or below NLS: left uncut
  std::uint32_t missing_pairs = 0;    // a ray missed
  std::vector<double> layer_step_mm;  // delta_i per grid cell (0 when not cut)
  std::vector<PlannedWaypoint> waypoints;
};

// D of Eq. 10: the largest |US - LS| over usable pairs that are not identical points.
double max_pair_distance_mm(const SurfaceGrid& grid);

// Eq. 10: n_c = ceil((D - M) / d) + 1.
std::uint32_t layer_count(double max_pair_distance_mm, double margin_mm, double layer_thickness_mm);

// Algorithm 2 on the grid: layers, serpentine order (rows boustrophedon, every odd layer the
// reverse of the even one, so that layer k ends where layer k + 1 starts), transit points over
// thin pairs, retracts around misses. Floor clearances are filled in from the floor model.
// Throws core::InvalidArgument when no pair can be cut (the lamina is at most M thick
// everywhere, or every ray missed).
LayeredPath interpolate_layers(const SurfaceGrid& grid, const FloorModel& floor,
                               const LayerOptions& options);

// Blend radii (METHOD §5): 0 at the ends and at retract corners, at most blend_fraction of the
// shorter adjacent segment and blend_max_mm, and reduced (halved, down to 0) until the blend
// curve stays above the floor (see blend_curve_clearance_mm).
void assign_blend_radii(std::vector<PlannedWaypoint>& waypoints, const FloorModel& floor,
                        const LayerOptions& options);

// The blend around waypoint i modelled as the quadratic Bezier from the entry point (r before
// p_i on the incoming segment) over p_i to the exit point (r after it): a UR blend stays inside
// that triangle. Lowest clearance above the floor along it, sampled every 0.05 mm.
double blend_curve_clearance_mm(const Eigen::Vector3d& prev, const Eigen::Vector3d& p,
                                const Eigen::Vector3d& next, double radius_mm,
                                const FloorModel& floor);

}  // namespace lamina::planner
