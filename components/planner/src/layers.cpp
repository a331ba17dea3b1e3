#include "lamina/planner/layers.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "lamina/core/errors.hpp"

namespace lamina::planner {

const char* to_string(WaypointKind kind) {
  switch (kind) {
    case WaypointKind::Cut:
      return "cut";
    case WaypointKind::Transit:
      return "transit";
    case WaypointKind::Retract:
      return "retract";
  }
  return "?";
}

void LayerOptions::validate() const {
  auto finite = [](double v, const char* name) {
    if (!std::isfinite(v)) throw core::InvalidArgument(std::string(name) + " must be finite");
  };
  finite(margin_mm, "margin_mm");
  finite(layer_thickness_mm, "layer_thickness_mm");
  finite(burr_radius_mm, "burr_radius_mm");
  finite(blend_max_mm, "blend_max_mm");
  finite(retract_clearance_mm, "retract_clearance_mm");
  if (margin_mm < 0)
    throw core::InvalidArgument("margin_mm must be >= 0, got " + std::to_string(margin_mm));
  if (burr_radius_mm <= 0)
    throw core::InvalidArgument("burr_radius_mm must be > 0, got " +
                                std::to_string(burr_radius_mm));
  if (layer_thickness_mm <= 0)
    throw core::InvalidArgument("layer_thickness_mm must be > 0, got " +
                                std::to_string(layer_thickness_mm));
  if (layer_thickness_mm > burr_radius_mm) {
    throw core::InvalidArgument("layer_thickness_mm " + std::to_string(layer_thickness_mm) +
                                " is larger than the burr radius " +
                                std::to_string(burr_radius_mm) + " (METHOD §5: d <= r_b)");
  }
  if (blend_max_mm < 0) throw core::InvalidArgument("blend_max_mm must be >= 0");
  if (!(blend_fraction > 0 && blend_fraction < 0.5))
    throw core::InvalidArgument("blend_fraction must be in (0, 0.5)");
  if (retract_clearance_mm < 0) throw core::InvalidArgument("retract_clearance_mm must be >= 0");
  if (!(floor_allowance_mm >= 0) || floor_allowance_mm > layer_thickness_mm) {
    throw core::InvalidArgument("floor_allowance_mm must be in [0, layer_thickness_mm]");
  }
}

double max_pair_distance_mm(const SurfaceGrid& grid) {
  double D = 0;
  for (const auto& c : grid.cells) {
    if (!c.usable()) continue;
    const double dist = (c.upper_image_mm - c.lower_image_mm).norm();
    if (dist > 1e-9) D = std::max(D, dist);
  }
  return D;
}

std::uint32_t layer_count(double D, double M, double d) {
  if (!(d > 0)) throw core::InvalidArgument("layer thickness must be > 0");
  if (!(D > M))
    throw core::InvalidArgument("nothing to cut: the thickest pair (" + std::to_string(D) +
                                " mm) is not thicker than the margin (" + std::to_string(M) +
                                " mm)");
  // A hair of tolerance so that (D - M) / d landing on an integer by arithmetic does not add a
  // layer.
  return static_cast<std::uint32_t>(std::ceil((D - M) / d - 1e-9)) + 1;
}

LayeredPath interpolate_layers(const SurfaceGrid& grid, const FloorModel& floor,
                               const LayerOptions& o) {
  o.validate();
  grid.validate();
  const Eigen::Vector3d up = grid.up_image.normalized();
  LayeredPath out;
  out.layer_step_mm.assign(grid.cells.size(), 0.0);

  const double D = max_pair_distance_mm(grid);
  out.max_pair_distance_mm = D;
  if (grid.usable_count() == 0)
    throw core::InvalidArgument("nothing to cut: no light found both lamina surfaces");
  const std::uint32_t nc = layer_count(D, o.margin_mm, o.layer_thickness_mm);
  out.layer_count = nc;

  // Per pair: height of US above NLS along N_d. The sampler's pairs are collinear with N_d, so
  // this is |US - NLS| of Eq. 10; for pairs that are not, the projection keeps layer n_c - 1 at
  // the floor's height instead of below it.
  enum class Role : std::uint8_t { Cut, Thin, Missing };
  std::vector<Role> role(grid.cells.size(), Role::Missing);
  std::vector<Eigen::Vector3d> nls(grid.cells.size(), Eigen::Vector3d::Zero());
  double safe_height = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < grid.cells.size(); ++i) {
    const auto& c = grid.cells[i];
    if (!c.usable()) {
      ++out.missing_pairs;
      continue;
    }
    // The lowest the path goes: NLS plus the tracking allowance.
    nls[i] = c.lower_image_mm + (o.margin_mm + o.floor_allowance_mm) * up;
    safe_height = std::max(safe_height, c.upper_image_mm.dot(up));
    const double h = (c.upper_image_mm - nls[i]).dot(up);
    if (h <= 1e-9) {
      role[i] = Role::Thin;
      ++out.thin_pairs;
      continue;
    }
    role[i] = Role::Cut;
    ++out.cut_pairs;
    out.layer_step_mm[i] = h / static_cast<double>(nc - 1);
  }
  if (out.cut_pairs == 0)
    throw core::InvalidArgument("nothing to cut: every pair is at most the margin thick");
  safe_height += o.retract_clearance_mm;

  // Serpentine cell order of an even layer: rows in order, even rows over increasing columns,
  // odd rows back. Missing cells are left out; where two consecutive cells are not grid
  // neighbours the tool retracts over the gap.
  std::vector<std::uint32_t> order;
  order.reserve(grid.cells.size());
  for (std::uint32_t r = 0; r < grid.rows; ++r) {
    for (std::uint32_t k = 0; k < grid.cols; ++k) {
      const std::uint32_t c = (r % 2 == 0) ? k : grid.cols - 1 - k;
      const std::uint32_t i = r * grid.cols + c;
      if (role[i] != Role::Missing) order.push_back(i);
    }
  }
  auto neighbours = [&](std::uint32_t a, std::uint32_t b) {
    const auto& ca = grid.cells[a];
    const auto& cb = grid.cells[b];
    // Four-neighbours only: along a diagonal the bilinear floor is a saddle that can rise above
    // the straight move between two points on the floor.
    return std::abs(static_cast<int>(ca.row) - static_cast<int>(cb.row)) +
               std::abs(static_cast<int>(ca.col) - static_cast<int>(cb.col)) <=
           1;
  };
  auto lifted = [&](const Eigen::Vector3d& p) {
    return Eigen::Vector3d(p + (safe_height - p.dot(up)) * up);
  };

  for (std::uint32_t k = 0; k < nc; ++k) {
    // Algorithm 2 line 11: odd layers run the even order backwards, so each layer starts where
    // the previous one ended and the tool only steps down.
    std::vector<std::uint32_t> layer_order = order;
    if (k % 2 == 1) std::reverse(layer_order.begin(), layer_order.end());
    for (std::size_t n = 0; n < layer_order.size(); ++n) {
      const std::uint32_t i = layer_order[n];
      const auto& c = grid.cells[i];
      PlannedWaypoint w;
      w.layer = k;
      w.cell = i;
      if (role[i] == Role::Cut) {
        w.kind = WaypointKind::Cut;
        w.cut_depth_mm = out.layer_step_mm[i];
        w.tip_image_mm = c.upper_image_mm - static_cast<double>(k) * out.layer_step_mm[i] * up;
        if (k == nc - 1)
          w.tip_image_mm =
              nls[i] + (c.upper_image_mm - nls[i] - (c.upper_image_mm - nls[i]).dot(up) * up);
      } else {
        w.kind = WaypointKind::Transit;
        w.tip_image_mm = nls[i];
      }
      if (!out.waypoints.empty() && n > 0 && !neighbours(layer_order[n - 1], i)) {
        const Eigen::Vector3d from = out.waypoints.back().tip_image_mm;
        PlannedWaypoint up1, up2;
        up1.kind = up2.kind = WaypointKind::Retract;
        up1.layer = up2.layer = k;
        up1.tip_image_mm = lifted(from);
        up2.tip_image_mm = lifted(w.tip_image_mm);
        out.waypoints.push_back(up1);
        out.waypoints.push_back(up2);
      }
      out.waypoints.push_back(w);
    }
  }
  // Consecutive identical points (a transit cell at the layer switch) are one move of length
  // zero, which the robot cannot blend; drop the repeat.
  std::vector<PlannedWaypoint> dedup;
  dedup.reserve(out.waypoints.size());
  for (const auto& w : out.waypoints) {
    if (!dedup.empty() && (dedup.back().tip_image_mm - w.tip_image_mm).norm() < 1e-6) continue;
    dedup.push_back(w);
  }
  out.waypoints = std::move(dedup);
  // Approach from straight above the first point and leave straight up from the last, at the
  // safe height: the robot comes from wherever it stands, and that move must be through air.
  {
    PlannedWaypoint approach, departure;
    approach.kind = departure.kind = WaypointKind::Retract;
    approach.layer = 0;
    departure.layer = nc - 1;
    approach.tip_image_mm = lifted(out.waypoints.front().tip_image_mm);
    departure.tip_image_mm = lifted(out.waypoints.back().tip_image_mm);
    out.waypoints.insert(out.waypoints.begin(), approach);
    out.waypoints.push_back(departure);
  }
  for (auto& w : out.waypoints) {
    const double c = floor.clearance_mm(w.tip_image_mm);
    // A point on NLS computes to +-1e-12; it is on the floor, not below it (a real violation
    // stays negative for verification to find).
    w.floor_clearance_mm = (c < 0 && c >= -kFloorTolerance_mm) ? 0.0 : c;
  }
  return out;
}

double blend_curve_clearance_mm(const Eigen::Vector3d& prev, const Eigen::Vector3d& p,
                                const Eigen::Vector3d& next, double r, const FloorModel& floor) {
  if (r <= 0) return floor.clearance_mm(p);
  const Eigen::Vector3d a = p + r * (prev - p).normalized();
  const Eigen::Vector3d b = p + r * (next - p).normalized();
  const int n = std::max(2, static_cast<int>(std::ceil(2 * r / 0.05)));
  double lowest = std::numeric_limits<double>::infinity();
  for (int s = 0; s <= n; ++s) {
    const double t = static_cast<double>(s) / n;
    const Eigen::Vector3d q = (1 - t) * (1 - t) * a + 2 * t * (1 - t) * p + t * t * b;
    lowest = std::min(lowest, floor.clearance_mm(q));
  }
  return lowest;
}

void assign_blend_radii(std::vector<PlannedWaypoint>& w, const FloorModel& floor,
                        const LayerOptions& o) {
  for (std::size_t i = 0; i < w.size(); ++i) {
    w[i].blend_radius_mm = 0;
    if (i == 0 || i + 1 == w.size()) continue;
    // A retract corner is a change of direction of 90 degrees through air: stopping there
    // costs nothing and keeps the lift exactly vertical.
    if (w[i].kind == WaypointKind::Retract || w[i - 1].kind == WaypointKind::Retract ||
        w[i + 1].kind == WaypointKind::Retract)
      continue;
    const double prev_len = (w[i].tip_image_mm - w[i - 1].tip_image_mm).norm();
    const double next_len = (w[i + 1].tip_image_mm - w[i].tip_image_mm).norm();
    double r = std::min(o.blend_max_mm, o.blend_fraction * std::min(prev_len, next_len));
    // Halve until the blend curve stays above the floor (at a peak between a deep cut and a
    // transit point the curve passes below the corner), at most 6 times, then no blend.
    int tries = 0;
    while (r > 0 &&
           blend_curve_clearance_mm(w[i - 1].tip_image_mm, w[i].tip_image_mm, w[i + 1].tip_image_mm,
                                    r, floor) < -kFloorTolerance_mm) {
      r = (++tries > 6) ? 0.0 : 0.5 * r;
    }
    w[i].blend_radius_mm = r;
  }
}

}  // namespace lamina::planner
