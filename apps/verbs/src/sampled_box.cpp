#include "lamina/verbs/sampled_box.hpp"

#include <chrono>

#include "lamina/imaging_dds/box_transport.hpp"
#include "lamina/roi/roi.hpp"

namespace lamina::verbs {

namespace {
double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace

SampledBox sample_box(const imaging::Volume& volume, const imaging::BoundingBox& box,
                      std::uint32_t max_points, std::uint32_t box_revision) {
  SampledBox out;
  sampler::SamplerOptions so;
  so.max_points = max_points;
  auto t = std::chrono::steady_clock::now();
  roi::RoiOptions ro;
  ro.window = so.window;
  ro.isoline_gray = so.isoline_gray;
  const auto filtered = roi::extract_roi(volume, box, ro).filtered;
  out.roi_ms = ms_since(t);
  t = std::chrono::steady_clock::now();
  out.samples = sampler::sample_surfaces(filtered, box, so);
  out.sample_ms = ms_since(t);
  const auto& s = out.samples;
  auto& g = out.grid;
  g.volume_id = imaging::derived_volume_id(box.box_id, box_revision);
  g.box_id = s.box_id;
  g.box_revision = box_revision;
  g.rows = s.rows;
  g.cols = s.cols;
  g.up_image = s.up_direction;
  for (const auto& c : s.cells) {
    planner::SurfaceCell cell;
    cell.row = c.row;
    cell.col = c.col;
    cell.upper_hit = c.upper.hit();
    cell.lower_hit = c.lower.hit();
    cell.upper_image_mm = c.upper.p_image_mm;
    cell.lower_image_mm = c.lower.p_image_mm;
    g.cells.push_back(cell);
  }
  return out;
}

}  // namespace lamina::verbs
