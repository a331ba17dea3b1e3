// The whole planning step (METHOD §5-8): surface pairs -> densified grid -> layers -> virtual
// force -> velocity -> blends -> robot coordinates -> verification -> content hash. Plain C++;
// the planner component and `lamina plan` both call make_plan().
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "lamina/imaging/volume.hpp"
#include "lamina/planner/layers.hpp"
#include "lamina/planner/surface_grid.hpp"
#include "lamina/planner/velocity.hpp"
#include "lamina/planner/virtual_force.hpp"

namespace lamina::planner {

// The registration the plan is executed under (METHOD §4): T_robot_image maps frame I into R.
struct RegistrationInput {
  std::string registration_id;
  Eigen::Matrix4d T_robot_image = Eigen::Matrix4d::Identity();
  bool valid = false;
  std::int64_t stamp_ns = 0;  // CLOCK_REALTIME when it was computed; 0: unknown
  double fre_image_tracker_mm = -1;
  double fre_tracker_robot_mm = -1;
  double predicted_tre_mm = -1;
};

struct PlanOptions {
  LayerOptions layers;
  VelocityOptions velocity;
  VirtualForceOptions force;
  // Stepover densification: keep the scallop between passes at or under this height (mm);
  // 0 plans on the light grid as sampled (the paper's behaviour).
  double scallop_tolerance_mm = 0.1;
  // Verification: a registration older than this is refused (s); the monitor watches the
  // markers for motion after that (safety rule 4).
  double max_registration_age_s = 1800;
  // Verification: the registration's predicted TRE at the target may use at most this fraction
  // of the margin M (1: a TRE as large as the margin is the most accepted). A registration that
  // states no TRE (negative: unknown, as from a JSON file without one) is not checked here.
  double max_tre_fraction_of_margin = 1.0;
  // The bit's ball centre in the flange frame E (the tool calibration: pivoting the ball in a
  // divot keeps its centre fixed). The program's TCP is the ball's tip, r_b further along the
  // bit axis (flange +z), because waypoints are tip positions G: set_tcp(centre + r_b z_E).
  Eigen::Vector3d tcp_offset_mm = Eigen::Vector3d::Zero();
  double acceleration_m_s2 = 0.5;
  unsigned threads = 0;
  // Throws core::InvalidArgument naming the field.
  void validate() const;
};

struct Violation {
  std::string check;  // floor | speed | blend | continuity | registration | layers | values
  std::int64_t waypoint = -1;  // index, -1 when not about one waypoint
  std::string message;
};

struct PlanTimings {
  double densify_ms = 0, interpolation_ms = 0, virtual_force_ms = 0, velocity_ms = 0, blends_ms = 0,
         verify_ms = 0, script_ms = 0, total_ms = 0;
};

struct Plan {
  std::string volume_id, box_id, registration_id;
  std::uint32_t box_revision = 0;
  PlanOptions options;
  std::uint32_t grid_rows = 0, grid_cols = 0;  // as sampled
  std::uint32_t plan_rows = 0, plan_cols = 0;  // after transposition and densification
  bool transposed = false;                     // passes run along the sampled grid's columns
  std::uint32_t densify_factor = 1;
  double grid_stepover_mm = 0, plan_stepover_mm = 0;
  double grid_scallop_mm = 0, plan_scallop_mm = 0;  // ridge height between passes
  Eigen::Vector3d up_image = Eigen::Vector3d::UnitZ();
  Eigen::Vector3d up_robot = Eigen::Vector3d::UnitZ();
  std::optional<RegistrationInput> registration;
  SurfaceGrid grid;           // as sampled: verification rebuilds the floor from it, independently
  SurfaceGrid planning_grid;  // passes along its rows (the longer grid edge), rows densified;
                              // waypoint cell indices refer to it
  LayeredPath path;
  std::vector<Violation> violations;  // empty: verified
  std::string plan_hash;              // "xxh3_128:<32 hex>" over the canonical content
  std::string urscript;               // only for a verified plan
  PlanTimings timings;
  bool verified() const { return violations.empty() && !plan_hash.empty(); }
  const std::vector<PlannedWaypoint>& waypoints() const { return path.waypoints; }
};

// Plans and verifies. Throws core::InvalidArgument for input that cannot give a plan at all
// (bad options, bad grid, nothing to cut); a plan that is made but fails verification is
// returned with its violations, no hash and no program. now_ns: CLOCK_REALTIME for the
// registration's age.
Plan make_plan(const SurfaceGrid& grid, const imaging::Volume& volume,
               const std::optional<RegistrationInput>& registration, const PlanOptions& options,
               std::int64_t now_ns);

// The independent check before anything can be sent (METHOD §5, §8): every waypoint and every
// segment and blend curve at or above NLS, every speed in [v_min, v_max], blend radii valid
// (>= 0, 0 at the ends, neighbours never overlapping), the path continuous (finite, no
// zero-length or overlong moves), the layer count of Eq. 10, a registration present, valid,
// rigid and fresh, robot coordinates equal to T_robot_image applied to the image ones. The
// floor is rebuilt from plan.grid (the grid as sampled, not the densified one the planner used;
// bilinear refinement reproduces the same floor, so any difference is a planner error).
// Returns every violation found (at most 100), the first one first.
std::vector<Violation> verify_plan(const Plan& plan, std::int64_t now_ns);

// Content hash over the canonical text of the plan (see canonical_text).
std::string plan_hash(const Plan& plan);
std::string canonical_text(const Plan& plan);

}  // namespace lamina::planner
