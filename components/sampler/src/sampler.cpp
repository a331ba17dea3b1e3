#include "lamina/sampler/sampler.hpp"

#include <algorithm>
#include <chrono>
#include <stdexcept>
#include <thread>

#include <nlohmann/json.hpp>

#include "lamina/core/errors.hpp"

namespace lamina::sampler {

std::size_t SurfaceSamples::hits_upper() const {
  return static_cast<std::size_t>(
      std::count_if(cells.begin(), cells.end(), [](const CellSample& c) { return c.upper.hit(); }));
}
std::size_t SurfaceSamples::hits_lower() const {
  return static_cast<std::size_t>(
      std::count_if(cells.begin(), cells.end(), [](const CellSample& c) { return c.lower.hit(); }));
}

namespace {
Eigen::Vector3d apply(const Eigen::Matrix4d& T, const Eigen::Vector3d& p) {
  return T.topLeftCorner<3, 3>() * p + T.topRightCorner<3, 1>();
}

bool overlaps(const imaging::Volume& v, const imaging::BoundingBox& box) {
  const auto vb = v.physical_bounds();
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = Eigen::Vector3d::Constant(-1e300);
  for (const auto& c : box.corners_image_mm()) {
    lo = lo.cwiseMin(c);
    hi = hi.cwiseMax(c);
  }
  return (lo.array() <= vb.max_mm.array()).all() && (hi.array() >= vb.min_mm.array()).all();
}
}  // namespace

SurfaceSamples sample_surfaces(const imaging::Volume& volume, const imaging::BoundingBox& box,
                               const SamplerOptions& options) {
  const auto t0 = std::chrono::steady_clock::now();
  box.validate();
  options.window.validate();
  if (!(options.isoline_gray > 0.0 && options.isoline_gray < 1.0)) {
    throw core::InvalidArgument("isoline must be a gray level strictly between 0 and 1");
  }
  if (!overlaps(volume, box))
    throw core::InvalidArgument("box '" + box.box_id + "' lies outside the volume");
  const double inset_mm =
      options.edge_inset_mm >= 0.0 ? options.edge_inset_mm : 2.0 * volume.spacing_mm().maxCoeff();
  const LightGrid grid = make_light_grid(box, options.max_points, inset_mm);

  SurfaceSamples out;
  out.box_id = box.box_id;
  out.rows = grid.rows;
  out.cols = grid.cols;
  out.isovalue = options.window.intensity_at_gray(options.isoline_gray);
  const Eigen::Matrix3d A = box.T_image_box.topLeftCorner<3, 3>();
  const auto& b = box.bounds_mm;
  const Eigen::Vector3d z_span = A * Eigen::Vector3d(0, 0, b[5] - b[4]);
  const double length_mm = z_span.norm();
  out.up_direction = z_span / length_mm;
  out.cells.resize(grid.lights.size());

  auto work = [&](std::size_t begin, std::size_t end) {
    for (std::size_t i = begin; i < end; ++i) {
      const Light& l = grid.lights[i];
      CellSample& c = out.cells[i];
      c.row = l.row;
      c.col = l.col;
      c.upper_light_image_mm = apply(box.T_image_box, Eigen::Vector3d(l.x_box, l.y_box, b[5]));
      c.lower_light_image_mm = apply(box.T_image_box, Eigen::Vector3d(l.x_box, l.y_box, b[4]));
      const RayHit up = first_crossing(volume, c.upper_light_image_mm, -out.up_direction, length_mm,
                                       out.isovalue, options.ray);
      const RayHit lo = first_crossing(volume, c.lower_light_image_mm, out.up_direction, length_mm,
                                       out.isovalue, options.ray);
      c.upper = SurfaceHit{up.outcome, up.p_image_mm};
      c.lower = SurfaceHit{lo.outcome, lo.p_image_mm};
    }
  };
  unsigned threads =
      options.threads ? options.threads : std::max(1u, std::thread::hardware_concurrency());
  // Threads only pay off for dense grids; 48 rays take well under a millisecond on one core.
  if (grid.lights.size() < 512) threads = 1;
  if (threads == 1) {
    work(0, grid.lights.size());
  } else {
    std::vector<std::thread> pool;
    const std::size_t n = grid.lights.size();
    for (unsigned t = 0; t < threads; ++t)
      pool.emplace_back(work, n * t / threads, n * (t + 1) / threads);
    for (auto& th : pool) th.join();
  }
  out.compute_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

std::string samples_to_json(const SurfaceSamples& s) {
  using nlohmann::json;
  auto vec = [](const Eigen::Vector3d& v) { return json::array({v.x(), v.y(), v.z()}); };
  json cells = json::array();
  for (const auto& c : s.cells) {
    json j = {{"row", c.row},
              {"col", c.col},
              {"upper_hit", c.upper.hit()},
              {"lower_hit", c.lower.hit()},
              {"upper_outcome", to_string(c.upper.outcome)},
              {"lower_outcome", to_string(c.lower.outcome)},
              {"upper_light_mm", vec(c.upper_light_image_mm)},
              {"lower_light_mm", vec(c.lower_light_image_mm)}};
    if (c.upper.hit()) j["upper_mm"] = vec(c.upper.p_image_mm);
    if (c.lower.hit()) j["lower_mm"] = vec(c.lower.p_image_mm);
    cells.push_back(j);
  }
  json out = {{"frame", "I (physical image coordinates, LPS, mm)"},
              {"box_id", s.box_id},
              {"rows", s.rows},
              {"cols", s.cols},
              {"isovalue", s.isovalue},
              {"up_direction", vec(s.up_direction)},
              {"hits_upper", s.hits_upper()},
              {"hits_lower", s.hits_lower()},
              {"compute_ms", s.compute_ms},
              {"cells", cells}};
  return out.dump(2) + "\n";
}

}  // namespace lamina::sampler
