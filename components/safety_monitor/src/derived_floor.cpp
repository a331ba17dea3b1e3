#include "lamina/safety_monitor/derived_floor.hpp"

#include <array>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <utility>

namespace lamina::safety_monitor {

namespace {

struct Frame {
  Eigen::Vector3d up, e1, e2;
  explicit Frame(const Eigen::Vector3d& u) : up(u.normalized()) {
    const Eigen::Vector3d any =
        std::abs(up.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY();
    e1 = up.cross(any).normalized();
    e2 = up.cross(e1);
  }
  Eigen::Vector2d lateral(const Eigen::Vector3d& p) const { return {p.dot(e1), p.dot(e2)}; }
};

// Barycentric weights of q in triangle (a, b, c), or none when it is outside or degenerate.
std::optional<Eigen::Vector3d> barycentric(const Eigen::Vector2d& q, const Eigen::Vector2d& a,
                                           const Eigen::Vector2d& b, const Eigen::Vector2d& c) {
  const Eigen::Vector2d v0 = b - a, v1 = c - a, v2 = q - a;
  const double den = v0.x() * v1.y() - v1.x() * v0.y();
  if (std::abs(den) < 1e-12) return std::nullopt;
  const double wb = (v2.x() * v1.y() - v1.x() * v2.y()) / den;
  const double wc = (v0.x() * v2.y() - v2.x() * v0.y()) / den;
  const double wa = 1.0 - wb - wc;
  constexpr double kEdge = -1e-6;  // a waypoint on a shared edge or corner belongs to both
  if (wa < kEdge || wb < kEdge || wc < kEdge) return std::nullopt;
  return Eigen::Vector3d(wa, wb, wc);
}

std::string mm(const Eigen::Vector3d& v) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.3f, %.3f, %.3f) mm", v.x(), v.y(), v.z());
  return buf;
}

// The pairs' lower hits by grid position and the grid's spacing, in the plane across up: built
// once per path, then asked once per waypoint.
class FloorIndex {
 public:
  FloorIndex(const SampledSurface& surface, const Eigen::Vector3d& up_robot, double margin_mm)
      : surface_(surface), f_(up_robot), margin_mm_(margin_mm) {
    for (const auto& p : surface.pairs)
      if (p.lower_hit && p.lower_robot_mm.allFinite()) at_[{p.row, p.col}] = &p;
    for (const auto& [key, p] : at_) {
      for (const auto& next :
           {std::make_pair(key.first, key.second + 1), std::make_pair(key.first + 1, key.second)}) {
        const auto it = at_.find(next);
        if (it != at_.end())
          spacing_ = std::min(
              spacing_,
              (f_.lateral(it->second->lower_robot_mm) - f_.lateral(p->lower_robot_mm)).norm());
      }
    }
  }

  std::optional<double> height_above(const Eigen::Vector3d& tip_robot_mm) const {
    if (!tip_robot_mm.allFinite()) return std::nullopt;
    const Eigen::Vector2d q = f_.lateral(tip_robot_mm);
    const double tip_height = tip_robot_mm.dot(f_.up);
    for (std::uint32_t r = 0; r + 1 < surface_.rows; ++r) {
      for (std::uint32_t c = 0; c + 1 < surface_.cols; ++c) {
        const SampledPair* A = corner(r, c);
        const SampledPair* B = corner(r, c + 1);
        const SampledPair* C = corner(r + 1, c);
        const SampledPair* D = corner(r + 1, c + 1);
        for (const auto& tri : {std::array<const SampledPair*, 3>{A, B, D},
                                std::array<const SampledPair*, 3>{A, D, C}}) {
          if (!tri[0] || !tri[1] || !tri[2]) continue;
          const auto w =
              barycentric(q, f_.lateral(tri[0]->lower_robot_mm), f_.lateral(tri[1]->lower_robot_mm),
                          f_.lateral(tri[2]->lower_robot_mm));
          if (!w) continue;
          const double lower = w->x() * tri[0]->lower_robot_mm.dot(f_.up) +
                               w->y() * tri[1]->lower_robot_mm.dot(f_.up) +
                               w->z() * tri[2]->lower_robot_mm.dot(f_.up);
          return tip_height - (lower + margin_mm_);
        }
      }
    }
    // Over no complete triangle (the grid's rim beside a miss): the nearest lower hit, if the
    // tip is within half the spacing of the grid from it.
    const SampledPair* nearest = nullptr;
    double best = std::numeric_limits<double>::infinity();
    for (const auto& [key, p] : at_) {
      const double d = (f_.lateral(p->lower_robot_mm) - q).norm();
      if (d < best) best = d, nearest = p;
    }
    if (!nearest || !(best <= 0.5 * spacing_)) return std::nullopt;
    return tip_height - (nearest->lower_robot_mm.dot(f_.up) + margin_mm_);
  }

 private:
  const SampledPair* corner(std::uint32_t r, std::uint32_t c) const {
    const auto it = at_.find({r, c});
    return it == at_.end() ? nullptr : it->second;
  }
  const SampledSurface& surface_;
  Frame f_;
  double margin_mm_;
  std::map<std::pair<std::uint32_t, std::uint32_t>, const SampledPair*> at_;
  double spacing_ = std::numeric_limits<double>::infinity();
};

}  // namespace

std::optional<double> height_above_derived_floor(const SampledSurface& surface,
                                                 const Eigen::Vector3d& up_robot, double margin_mm,
                                                 const Eigen::Vector3d& tip_robot_mm) {
  if (!(up_robot.norm() > 0)) return std::nullopt;
  return FloorIndex(surface, up_robot, margin_mm).height_above(tip_robot_mm);
}

std::string path_below_derived_floor(const Plan& plan, const SampledSurface& surface,
                                     double tolerance_mm) {
  if (!(plan.up_direction_robot.norm() > 0)) return "the plan's up direction is zero";
  const FloorIndex floor(surface, plan.up_direction_robot, plan.margin_mm);
  for (std::size_t i = 0; i < plan.points.size(); ++i) {
    const auto& w = plan.points[i];
    if (!w.on_bone) continue;
    const auto h = floor.height_above(w.tip_robot_mm);
    if (!h)
      return "waypoint " + std::to_string(i) + " at " + mm(w.tip_robot_mm) +
             " lies over no lower surface the sampler found in box '" + surface.box_id + "'";
    if (*h < -tolerance_mm) {
      char buf[160];
      std::snprintf(buf, sizeof buf,
                    " is %.3f mm below the floor the monitor derives (the sampled lower surface "
                    "+ margin %.3f mm)",
                    -*h, plan.margin_mm);
      return "waypoint " + std::to_string(i) + " at " + mm(w.tip_robot_mm) + buf;
    }
  }
  return "";
}

}  // namespace lamina::safety_monitor
