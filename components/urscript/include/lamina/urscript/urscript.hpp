// URScript for grinding: the program text made from a grinding path (METHOD §8: one
// movel(p[x,y,z,rx,ry,rz], a, v, r) per waypoint, v in m/s from speed_mm_s, r in m from
// blend_radius_mm, the TCP from the tool calibration via set_tcp, def ... end), and a parser of
// the subset the project sends (def/end, set_tcp, movel with a/v/r, stopl, textmsg, sleep),
// which the simulator executes and the adapter uses to follow progress. No DDS.
#pragma once

#include <Eigen/Core>

#include <optional>
#include <stdexcept>
#include <string>
#include <variant>
#include <vector>

#include "lamina/core/errors.hpp"

namespace lamina::urscript {

// A program that cannot be made or a script that does not parse (bad input, exit 2).
class ScriptError : public core::Error {
 public:
  using core::Error::Error;
};

struct ScriptWaypoint {
  Eigen::Vector3d tip_robot_mm = Eigen::Vector3d::Zero();  // bit tip G in frame R
  double speed_mm_s = 0;
  double blend_radius_mm = 0;
  double dwell_s = 0;  // sleep(dwell_s) after the move (a robot registration's stations)
  // This move's tool orientation in R (rotation vector, rad); empty: the program's
  // tool_rotvec_rad (a grinding plan holds one orientation; the robot registration's tour
  // tilts the bit at each station so that the touches also find the bit's offset).
  std::optional<Eigen::Vector3d> tool_rotvec_rad = std::nullopt;
};

struct ProgramOptions {
  std::string name = "lamina_grind";
  // TCP (bit tip) in the flange frame E, from the tool calibration (t_tool_tip_mm).
  Eigen::Vector3d tcp_offset_mm = Eigen::Vector3d::Zero();
  // Tool orientation in frame R (rotation vector, rad) held for every waypoint.
  Eigen::Vector3d tool_rotvec_rad = Eigen::Vector3d(0.0, 3.14159265358979323846, 0.0);
  double acceleration_m_s2 = 0.5;
  // textmsg("lamina:wp:<i>") before each movel, "lamina:done" at the end.
  bool progress_markers = true;
};

// Fixed-point text of v with `digits` decimals, without "-0.000": the same value always gives
// the same bytes (the program text, and the planner's hash text).
void append_fixed(std::string& out, double v, int digits);

// The tool orientation that points the tool's +z along -up (into the bone), as a rotation
// vector: the shortest rotation taking +z_R onto -up_robot. Deterministic for a given up.
Eigen::Vector3d tool_rotvec_pointing_down(const Eigen::Vector3d& up_robot);

// Deterministic program text (same input, same bytes). Throws ScriptError for an empty path,
// non-finite coordinates, speeds <= 0, or negative blend radii. Blend radii larger than 0.49 of
// an adjacent segment are reduced to that (UR skips moves whose blends overlap), and the last
// move always gets r = 0 (otherwise the arm never settles on it).
std::string generate_program(const std::vector<ScriptWaypoint>& waypoints,
                             const ProgramOptions& options);

// --- Parsed subset.
struct Pose {
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d rotvec_rad = Eigen::Vector3d::Zero();
};
struct SetTcp {
  Pose tcp;
};
struct MoveL {
  Pose target;
  double a_m_s2 = 1.2;
  double v_m_s = 0.25;
  double r_m = 0;
};
struct StopL {
  double a_m_s2 = 1.2;
};
struct TextMsg {
  std::string text;
};
struct Sleep {
  double seconds = 0;
};
using Statement = std::variant<SetTcp, MoveL, StopL, TextMsg, Sleep>;

struct Program {
  std::string name;     // empty for bare statements sent without def
  bool is_def = false;  // true: `def name():` ... `end`
  std::vector<Statement> statements;
};

// Parses one program (`def name():` ... `end`) or bare statement lines. Throws ScriptError with
// the line number for anything outside the subset or malformed (a real controller rejects such
// a program as a whole, so nothing of it runs).
Program parse_program(const std::string& text);

// The movel targets of a program, in order (progress tracking).
std::vector<MoveL> movel_targets(const Program& program);

}  // namespace lamina::urscript
