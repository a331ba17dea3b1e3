// Algorithm 1 on the analytic phantom: the mesh of the lamina lies on the analytic surfaces.
//
// What the mesh contains: at the reconstruction isovalue (840 HU) the cortical shell
// (1400 HU) is inside and both the soft tissue around it and the cancellous core (160-440 HU)
// are outside, so the surface is a hollow shell: the outer upper and lower lamina surfaces, the
// inner faces of the 1 mm cortex (where the core is thick enough to show), and caps where the
// box's side faces cut the bone. The caps are not anatomy: only vertices at least 1 mm inside
// the box's x and y faces are scored. Each is scored by its distance to the nearest of the
// four analytic boundaries in the anatomical frame A: upper surface, lower surface, and the
// inner cortical boundaries at 1 mm normal distance from each (the phantom's own definition of
// the cortex, PhantomModel::classify).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <set>
#include <utility>
#include <vector>

#include "lamina/imaging/phantom.hpp"
#include "lamina/roi/roi.hpp"

namespace {

using lamina::imaging::PhantomModel;
using lamina::imaging::PhantomOptions;

struct SurfaceScore {
  std::size_t scored = 0;
  double mean_mm = 0;
  double p95_mm = 0;
  double coverage_upper = 0;  // fraction of 1 mm footprint cells with a vertex on the upper surface
  double coverage_lower = 0;
};

// Normal distance (first order, as the phantom defines its cortex) from a height field.
template <class F>
double normal_distance(F&& height, double x, double y, double z) {
  const double h = 1e-4;
  const double fx = (height(x + h, y) - height(x - h, y)) / (2 * h);
  const double fy = (height(x, y + h) - height(x, y - h)) / (2 * h);
  return (height(x, y) - z) / std::sqrt(1 + fx * fx + fy * fy);
}

SurfaceScore score(const PhantomModel& model, const lamina::roi::Mesh& mesh, double on_surface_mm) {
  const auto box = model.default_box();  // box coordinates are frame A
  const double xs = box.bounds_mm[0] + 1, xe = box.bounds_mm[1] - 1;
  const double ys = box.bounds_mm[2] + 1, ye = box.bounds_mm[3] - 1;
  const auto upper = [&](double x, double y) { return model.upper_surface_z(x, y); };
  const auto lower = [&](double x, double y) { return model.lower_surface_z(x, y); };
  std::vector<double> distances;
  std::set<std::pair<int, int>> cells_upper, cells_lower;
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    const Eigen::Vector3d p_image(mesh.vertices_mm[3 * v], mesh.vertices_mm[3 * v + 1],
                                  mesh.vertices_mm[3 * v + 2]);
    const Eigen::Vector3d p = model.image_to_anat(p_image);
    if (p.x() < xs || p.x() > xe || p.y() < ys || p.y() > ye) continue;
    const double du = normal_distance(upper, p.x(), p.y(), p.z());   // > 0 below the upper surface
    const double dl = -normal_distance(lower, p.x(), p.y(), p.z());  // > 0 above the lower surface
    const double ct = PhantomModel::cortical_thickness_mm();
    distances.push_back(
        std::min({std::abs(du), std::abs(du - ct), std::abs(dl), std::abs(dl - ct)}));
    const std::pair<int, int> cell{int(std::floor(p.x() - xs)), int(std::floor(p.y() - ys))};
    if (std::abs(du) < on_surface_mm) cells_upper.insert(cell);
    if (std::abs(dl) < on_surface_mm) cells_lower.insert(cell);
  }
  SurfaceScore s;
  s.scored = distances.size();
  if (distances.empty()) return s;
  double sum = 0;
  for (double d : distances) sum += d;
  s.mean_mm = sum / double(distances.size());
  std::sort(distances.begin(), distances.end());
  s.p95_mm = distances[distances.size() * 95 / 100];
  // The footprint's cells, enumerated on a fine grid (the last row and column are partial).
  std::set<std::pair<int, int>> cells;
  for (double x = xs; x <= xe; x += 0.05)
    for (double y = ys; y <= ye; y += 0.05)
      cells.insert({int(std::floor(x - xs)), int(std::floor(y - ys))});
  const auto covered = [&](const std::set<std::pair<int, int>>& hit) {
    std::size_t n = 0;
    for (const auto& c : cells) n += hit.count(c);
    return double(n) / double(cells.size());
  };
  s.coverage_upper = covered(cells_upper);
  s.coverage_lower = covered(cells_lower);
  return s;
}

void print(const char* what, const SurfaceScore& s, const lamina::roi::RoiResult& r) {
  std::cout << what << ": " << r.mesh.triangle_count() << " triangles, " << s.scored
            << " interior vertices, mean distance " << s.mean_mm << " mm, p95 " << s.p95_mm
            << " mm, coverage upper " << s.coverage_upper << " lower " << s.coverage_lower
            << "; crop+fill " << r.timings.crop_fill_ms << " ms, median " << r.timings.median_ms
            << " ms, isosurface " << r.timings.isosurface_ms << " ms\n";
}

PhantomOptions clean_phantom() {
  PhantomOptions o;
  o.noise_sigma_hu =
      0.0;  // deterministic and noise-free; blur (0.2 mm PSF) and partial volume stay
  o.fov_mm = Eigen::Vector3d(36.0, 36.0, 36.0);  // enough for the default box, and quick to build
  return o;
}

}  // namespace

TEST(RoiPhantom, LaminaMeshLiesWithinHalfAVoxelOfTheAnalyticSurfaces) {
  const PhantomModel model(clean_phantom());
  const auto volume = lamina::imaging::generate_phantom(model);
  const auto result = lamina::roi::extract_roi(volume, model.default_box());
  ASSERT_FALSE(result.mesh.empty());
  EXPECT_DOUBLE_EQ(result.isovalue, 840.0);
  const double voxel = 0.3;
  const auto s = score(model, result.mesh, 0.5 * voxel);
  print("isotropic 0.3 mm", s, result);
  ASSERT_GT(s.scored, 1000u);
  EXPECT_LT(s.mean_mm, 0.5 * voxel);
  EXPECT_LT(s.p95_mm, voxel);
  // Both lamina surfaces are there over the whole interior footprint, not just somewhere.
  EXPECT_GT(s.coverage_upper, 0.95);
  EXPECT_GT(s.coverage_lower, 0.95);
  EXPECT_GT(result.timings.median_ms, 0.0);
  EXPECT_GT(result.timings.isosurface_ms, 0.0);
  EXPECT_NEAR(result.timings.total_ms,
              result.timings.crop_fill_ms + result.timings.median_ms + result.timings.isosurface_ms,
              0.5);
}

TEST(RoiPhantom, ObliqueAnisotropicVolumeGivesTheMeshInTheSamePhysicalPlace) {
  PhantomOptions o = clean_phantom();
  o.spacing_mm = Eigen::Vector3d(0.3, 0.4, 0.45);
  o.direction = lamina::imaging::rotation_about_axis(Eigen::Vector3d(1, 2, 3), 25.0);
  const PhantomModel model(o);
  const auto volume = lamina::imaging::generate_phantom(model);
  const auto result = lamina::roi::extract_roi(volume, model.default_box());
  ASSERT_FALSE(result.mesh.empty());
  const double voxel = o.spacing_mm.maxCoeff();
  const auto s = score(model, result.mesh, 0.5 * voxel);
  print("oblique 0.3 x 0.4 x 0.45 mm", s, result);
  ASSERT_GT(s.scored, 500u);
  EXPECT_LT(s.mean_mm, 0.5 * voxel);
  EXPECT_LT(s.p95_mm, voxel);
  EXPECT_GT(s.coverage_upper, 0.95);
  EXPECT_GT(s.coverage_lower, 0.95);
  // The filtered ROI keeps the oblique geometry.
  EXPECT_TRUE(result.filtered.direction().isApprox(o.direction, 1e-12));
  EXPECT_TRUE(result.filtered.spacing_mm().isApprox(o.spacing_mm, 1e-12));
}

TEST(RoiPhantom, ScoringRejectsAMisplacedMesh) {
  // The score must be able to fail: the same mesh shifted by 0.6 mm (two voxels) along the lamina
  // normal is out of tolerance.
  const PhantomModel model(clean_phantom());
  const auto volume = lamina::imaging::generate_phantom(model);
  auto result = lamina::roi::extract_roi(volume, model.default_box());
  const Eigen::Vector3d up = model.up_direction_image() * 0.6;
  for (std::size_t v = 0; v < result.mesh.vertex_count(); ++v) {
    for (int a = 0; a < 3; ++a) result.mesh.vertices_mm[3 * v + a] += static_cast<float>(up[a]);
  }
  const auto s = score(model, result.mesh, 0.15);
  EXPECT_GT(s.mean_mm, 0.15);
}

TEST(RoiPhantom, FillMinusThousandGivesTheSameLaminaAsTheInBoxMinimum) {
  const PhantomModel model(clean_phantom());
  const auto volume = lamina::imaging::generate_phantom(model);
  lamina::roi::RoiOptions o;
  o.fill_mode = lamina::roi::FillMode::kValue;
  o.fill_value = -1000;
  const auto air = lamina::roi::extract_roi(volume, model.default_box(), o);
  const auto s = score(model, air.mesh, 0.15);
  EXPECT_EQ(air.fill_value, -1000);
  EXPECT_LT(s.mean_mm, 0.15);
  const auto dflt = lamina::roi::extract_roi(volume, model.default_box());
  EXPECT_GT(dflt.fill_value, -1000);  // soft tissue is the minimum in this box
}
