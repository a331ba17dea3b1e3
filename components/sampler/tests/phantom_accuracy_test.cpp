// Hit points against the phantom's analytic lamina surfaces (METHOD §3; issue: noise-free
// phantom at 0.3 mm: median |error| <= 0.05 mm, max <= 0.15 mm).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include <Eigen/Geometry>
#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "lamina/core/errors.hpp"
#include "lamina/imaging/phantom.hpp"
#include "lamina/sampler/sampler.hpp"

using namespace lamina;
using imaging::PhantomModel;
using imaging::PhantomOptions;

namespace {

struct Errors {
  std::vector<double> upper, lower;
  double median(std::vector<double> v) const {
    if (v.empty()) return NAN;
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  }
  double max(const std::vector<double>& v) const {
    return v.empty() ? NAN : *std::max_element(v.begin(), v.end());
  }
  std::vector<double> all() const {
    auto a = upper;
    a.insert(a.end(), lower.begin(), lower.end());
    return a;
  }
};

// Normal distance from a point to the analytic surface z = f(x, y) in frame A (the surfaces
// are gentle: first order in the slope is enough at these distances).
double surface_distance(const PhantomModel& m, const Eigen::Vector3d& p_image, bool upper) {
  const Eigen::Vector3d a = m.image_to_anat(p_image);
  const double h = 1e-4;
  auto f = [&](double x, double y) {
    return upper ? m.upper_surface_z(x, y) : m.lower_surface_z(x, y);
  };
  const double fx = (f(a.x() + h, a.y()) - f(a.x() - h, a.y())) / (2 * h);
  const double fy = (f(a.x(), a.y() + h) - f(a.x(), a.y() - h)) / (2 * h);
  return std::abs(a.z() - f(a.x(), a.y())) / std::sqrt(1 + fx * fx + fy * fy);
}

// Only hits over the lamina's interior count: a tilted box's corner rays may meet the
// spinous process or a pedicle, which are bone but not the surfaces measured here.
bool over_lamina(const PhantomModel& m, const Eigen::Vector3d& p_image) {
  const Eigen::Vector3d a = m.image_to_anat(p_image);
  for (double dx : {-0.6, 0.0, 0.6})
    for (double dy : {-0.6, 0.0, 0.6})
      if (!m.lamina_exists_at(a.x() + dx, a.y() + dy)) return false;
  return true;
}

// Where the analytic model says a ray first meets bone (cortical or cancellous), marching the
// region function in 0.01 mm steps; nullopt when it meets none.
std::optional<Eigen::Vector3d> analytic_first_bone(const PhantomModel& m,
                                                   const Eigen::Vector3d& start,
                                                   const Eigen::Vector3d& dir, double length_mm) {
  for (double t = 0; t <= length_mm; t += 0.01) {
    const Eigen::Vector3d p = start + t * dir;
    const auto r = m.region_at_image(p);
    if (r == imaging::Region::kCortical || r == imaging::Region::kCancellous) return p;
  }
  return std::nullopt;
}

// True when bone lies within half a millimetre of the ray before it reaches `until_mm`: the
// scanner blur then lifts the field through the isovalue early, a tangent effect of a
// neighbouring structure (a pedicle), not an error of the sampler.
bool grazes_other_bone(const PhantomModel& m, const Eigen::Vector3d& start,
                       const Eigen::Vector3d& dir, double until_mm) {
  const Eigen::Vector3d u = dir.unitOrthogonal(), v = dir.cross(u);
  for (double t = 0; t < until_mm - 0.5; t += 0.05) {
    const Eigen::Vector3d offsets[4] = {u, -u, v, -v};
    for (const Eigen::Vector3d& off : offsets) {
      const auto r = m.region_at_image(start + t * dir + 0.5 * off);
      if (r == imaging::Region::kCortical || r == imaging::Region::kCancellous) return true;
    }
  }
  return false;
}

// A hit counts against the lamina's surface only if the model agrees that the ray's first
// bone is that surface; a tilted box's corner rays may first meet the spinous process or a
// pedicle, which are bone too but not the surfaces measured here.
Errors measure(const PhantomModel& m, const sampler::SurfaceSamples& s) {
  Errors e;
  const double length = 100.0;
  for (const auto& c : s.cells) {
    for (int w = 0; w < 2; ++w) {
      const bool upper = w == 0;
      const auto& h = upper ? c.upper : c.lower;
      if (!h.hit() || !over_lamina(m, h.p_image_mm)) continue;
      const Eigen::Vector3d start = upper ? c.upper_light_image_mm : c.lower_light_image_mm;
      const Eigen::Vector3d dir = upper ? -s.up_direction : s.up_direction;
      const auto truth = analytic_first_bone(m, start, dir, length);
      if (!truth || surface_distance(m, *truth, upper) > 0.02)
        continue;  // first bone is not this surface
      if (grazes_other_bone(m, start, dir, (*truth - start).norm())) continue;
      (upper ? e.upper : e.lower).push_back(surface_distance(m, h.p_image_mm, upper));
    }
  }
  return e;
}

// The isoline halfway between soft tissue (40 HU) and cortical bone (1400 HU): the level at
// which a blurred step sits exactly on the true edge. The default reconstruction isoline
// (170/255 of 690/900 = 840 HU, 59 % of the step) lies ~0.05 mm inside the bone by
// construction, whatever the sampler does; DefaultIsolineBias prints that.
sampler::SamplerOptions midpoint_isoline(std::uint32_t n = 48) {
  sampler::SamplerOptions o;
  o.max_points = n;
  o.isoline_gray = o.window.gray(0.5 * (40.0 + 1400.0));
  return o;
}

void report(const char* what, const Errors& e, const sampler::SurfaceSamples& s) {
  std::printf("%-44s cells %3zu  hits up/low %3zu/%3zu  |err| median %.4f mm  max %.4f mm\n", what,
              s.cells.size(), s.hits_upper(), s.hits_lower(), e.median(e.all()), e.max(e.all()));
}

PhantomOptions noise_free() {
  PhantomOptions o;
  o.noise_sigma_hu = 0.0;
  return o;
}

// The default box turned about its own z axis and tilted, still over the lamina.
imaging::BoundingBox rotated(const imaging::BoundingBox& box, double yaw_deg, double tilt_deg,
                             Eigen::Vector3d scale) {
  imaging::BoundingBox b = box;
  const auto& B = box.bounds_mm;
  const Eigen::Vector3d c((B[0] + B[1]) / 2, (B[2] + B[3]) / 2, (B[4] + B[5]) / 2);
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  M.topLeftCorner<3, 3>() = (Eigen::AngleAxisd(yaw_deg * M_PI / 180, Eigen::Vector3d::UnitZ()) *
                             Eigen::AngleAxisd(tilt_deg * M_PI / 180, Eigen::Vector3d::UnitX()))
                                .toRotationMatrix() *
                            scale.asDiagonal();
  M.topRightCorner<3, 1>() = c - M.topLeftCorner<3, 3>() * c;
  b.T_image_box = box.T_image_box * M;
  // Keep the scaled box the same physical size.
  for (int a = 0; a < 3; ++a) {
    const double mid = (B[2 * a] + B[2 * a + 1]) / 2,
                 half = (B[2 * a + 1] - B[2 * a]) / 2 / scale[a];
    b.bounds_mm[2 * a] = mid - half;
    b.bounds_mm[2 * a + 1] = mid + half;
  }
  return b;
}

}  // namespace

TEST(PhantomAccuracy, NoiseFreeDefaultBox) {
  const PhantomModel m(noise_free());
  const auto volume = imaging::generate_phantom(m);
  const auto box = m.default_box();
  const auto s = sampler::sample_surfaces(volume, box, midpoint_isoline());
  const auto edges = sampler::face_edges_mm(box);
  ASSERT_EQ(s.cells.size(), sampler::grid_size(edges.maxCoeff(), edges.minCoeff(), 48).count());
  const auto e = measure(m, s);
  report("noise-free, default box", e, s);
  EXPECT_EQ(e.all().size(), 2 * s.cells.size());
  EXPECT_EQ(s.hits_upper(), s.cells.size());
  EXPECT_EQ(s.hits_lower(), s.cells.size());
  EXPECT_LE(e.median(e.all()), 0.05);
  EXPECT_LE(e.max(e.all()), 0.15);
}

TEST(PhantomAccuracy, NoiseFreeRotatedUnequallyScaledBox) {
  const PhantomModel m(noise_free());
  const auto volume = imaging::generate_phantom(m);
  const auto box = rotated(m.default_box(), 25.0, 8.0, Eigen::Vector3d(1.3, 0.8, 1.1));
  const auto s = sampler::sample_surfaces(volume, box, midpoint_isoline(200));
  const auto e = measure(m, s);
  report("noise-free, rotated + scaled box, N = 200", e, s);
  EXPECT_GT(e.upper.size(), s.cells.size() * 8 / 10);
  EXPECT_GT(e.lower.size(), s.cells.size() * 8 / 10);
  EXPECT_LE(e.median(e.all()), 0.05);
  EXPECT_LE(e.max(e.all()), 0.15);
}

TEST(PhantomAccuracy, ObliqueVolume) {
  PhantomOptions o = noise_free();
  o.direction = imaging::rotation_about_axis(Eigen::Vector3d(1.0, 1.0, 0.3), 25.0);
  const PhantomModel m(o);
  const auto volume = imaging::generate_phantom(m);
  const auto s = sampler::sample_surfaces(volume, m.default_box(), midpoint_isoline());
  const auto e = measure(m, s);
  report("noise-free, oblique volume (25 deg)", e, s);
  EXPECT_EQ(s.hits_upper() + s.hits_lower(), 2 * s.cells.size());
  EXPECT_LE(e.median(e.all()), 0.05);
  EXPECT_LE(e.max(e.all()), 0.15);
}

TEST(PhantomAccuracy, ObliqueAnisotropicVolume) {
  PhantomOptions o = noise_free();
  o.direction = imaging::rotation_about_axis(Eigen::Vector3d(0.2, 1.0, 0.5), 30.0);
  o.spacing_mm = Eigen::Vector3d(0.3, 0.4, 0.6);
  const PhantomModel m(o);
  const auto volume = imaging::generate_phantom(m);
  const auto s = sampler::sample_surfaces(volume, m.default_box(), midpoint_isoline());
  const auto e = measure(m, s);
  report("noise-free, oblique + anisotropic 0.3/0.4/0.6", e, s);
  EXPECT_EQ(s.hits_upper() + s.hits_lower(), 2 * s.cells.size());
  // Coarser voxels: the bound scales with the largest spacing (0.6 / 0.3 = 2).
  EXPECT_LE(e.median(e.all()), 0.10);
  EXPECT_LE(e.max(e.all()), 0.30);
}

TEST(PhantomAccuracy, DefaultNoisePrintsFigures) {
  const PhantomModel m{PhantomOptions{}};
  const auto volume = imaging::generate_phantom(m);
  const auto s = sampler::sample_surfaces(volume, m.default_box(), midpoint_isoline());
  const auto e = measure(m, s);
  report("default noise (20 HU), no median filter", e, s);
  EXPECT_EQ(s.hits_upper() + s.hits_lower(), 2 * s.cells.size());
  EXPECT_LE(e.median(e.all()), 0.10);
}

TEST(PhantomAccuracy, DefaultIsolineBias) {
  // The same noise-free scene at the default reconstruction isoline: the hits sit on the 840 HU
  // level, which a blurred cortical edge reaches ~0.05 mm inside the bone.
  const PhantomModel m(noise_free());
  const auto volume = imaging::generate_phantom(m);
  const auto s = sampler::sample_surfaces(volume, m.default_box());
  const auto e = measure(m, s);
  report("noise-free, default isoline 170/255 (840 HU)", e, s);
  EXPECT_EQ(s.hits_upper() + s.hits_lower(), 2 * s.cells.size());
  EXPECT_LE(e.median(e.all()), 0.08);
  EXPECT_LE(e.max(e.all()), 0.15);
}

TEST(PhantomAccuracy, CellsBeyondTheLaminasEdgeAreMisses) {
  const PhantomModel m(noise_free());
  const auto volume = imaging::generate_phantom(m);
  auto box = m.default_box();
  // Extend the box inferiorly past the lamina's end (|y_A| <= 9): those lights see soft tissue.
  box.bounds_mm[2] = 2.0;
  box.bounds_mm[3] = 16.0;
  sampler::SamplerOptions o;
  o.max_points = 120;
  const auto s = sampler::sample_surfaces(volume, box, o);
  int checked_miss = 0, checked_hit = 0;
  for (const auto& c : s.cells) {
    const Eigen::Vector3d a = m.image_to_anat(c.upper_light_image_mm);
    // Ambiguous within a voxel of the edge: skip.
    const bool clearly_out =
        !m.lamina_exists_at(a.x(), a.y() - 0.6) && !m.lamina_exists_at(a.x(), a.y());
    const bool clearly_in =
        m.lamina_exists_at(a.x(), a.y() + 0.6) && m.lamina_exists_at(a.x(), a.y());
    if (clearly_out) {
      EXPECT_FALSE(c.upper.hit()) << "cell " << c.row << "," << c.col << " at y_A " << a.y();
      EXPECT_FALSE(c.lower.hit()) << "cell " << c.row << "," << c.col << " at y_A " << a.y();
      ++checked_miss;
    } else if (clearly_in) {
      EXPECT_TRUE(c.upper.hit() && c.lower.hit()) << "cell " << c.row << "," << c.col;
      ++checked_hit;
    }
  }
  EXPECT_GT(checked_miss, 10);
  EXPECT_GT(checked_hit, 10);
}

TEST(Sampler, BadInputsAreErrors) {
  const PhantomModel m(noise_free());
  const auto volume = imaging::generate_phantom(m);
  auto box = m.default_box();
  sampler::SamplerOptions o;
  o.max_points = 3;
  EXPECT_THROW(sampler::sample_surfaces(volume, box, o), lamina::core::InvalidArgument);
  auto far = box;
  far.T_image_box(0, 3) += 500.0;
  EXPECT_THROW(sampler::sample_surfaces(volume, far, {}), lamina::core::InvalidArgument);
  auto flat = box;
  flat.bounds_mm[1] = flat.bounds_mm[0];
  EXPECT_THROW(sampler::sample_surfaces(volume, flat, {}), lamina::core::InvalidArgument);
  auto nan = box;
  nan.bounds_mm[4] = NAN;
  EXPECT_THROW(sampler::sample_surfaces(volume, nan, {}), lamina::core::InvalidArgument);
}
