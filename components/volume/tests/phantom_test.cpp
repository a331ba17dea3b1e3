#include "lamina/core/errors.hpp"
#include "lamina/volume/phantom_files.hpp"
#include "lamina/volume/volume_io.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <Eigen/Geometry>

#include <chrono>
#include <cstdio>
#include <set>
#include <cmath>
#include <filesystem>
#include <fstream>

namespace lamina::volume {
namespace {
namespace fs = std::filesystem;

PhantomOptions small_options() {
  PhantomOptions o;
  o.spacing_mm = Eigen::Vector3d::Constant(0.5);  // keeps the determinism test quick
  return o;
}

PhantomOptions oblique_anisotropic_options() {
  PhantomOptions o;
  o.spacing_mm = Eigen::Vector3d(0.3, 0.45, 0.6);
  o.direction = rotation_about_axis(Eigen::Vector3d(1.0, 1.0, 0.3), 25.0);
  o.fov_mm = Eigen::Vector3d(66, 66, 60);  // the rotated grid still covers the anatomy
  o.seed = 7;
  return o;
}

TEST(Phantom, DeterministicForASeed) {
  const auto a = generate_phantom(small_options());
  const auto b = generate_phantom(small_options());
  EXPECT_EQ(a.checksum(), b.checksum());
  PhantomOptions other = small_options();
  other.seed = 2;
  EXPECT_NE(generate_phantom(other).checksum(), a.checksum());
}

TEST(Phantom, LaminaGeometryIsAsSpecified) {
  const PhantomModel m;
  for (double x = -16; x <= 16; x += 0.5) {
    for (double y = -9; y <= 9; y += 0.5) {
      const double t = m.lamina_thickness_mm(x, y);
      EXPECT_GE(t, 2.0);
      EXPECT_LE(t, 6.0);
      EXPECT_NEAR(m.upper_surface_z(x, y) - m.lower_surface_z(x, y), t, 1e-12);
    }
  }
  EXPECT_TRUE(m.lamina_exists_at(0, 0));
  EXPECT_FALSE(m.lamina_exists_at(0, 9.5));
  EXPECT_FALSE(m.lamina_exists_at(16.5, 0));
  // Up direction is +z_A = posterior = +y in LPS.
  EXPECT_TRUE(m.up_direction_image().isApprox(Eigen::Vector3d(0, 1, 0), 1e-12));
}

TEST(Phantom, RegionsAroundTheLaminaSurfaces) {
  const PhantomModel m;
  int n = 0;
  for (double x = 4.0; x <= 9.5; x += 0.5) {
    for (double y = -5.0; y <= 5.0; y += 0.5, ++n) {
      const double f = m.upper_surface_z(x, y), g = m.lower_surface_z(x, y);
      EXPECT_EQ(m.region_at_anat({x, y, f + 0.05}), Region::kSoft) << x << "," << y;
      EXPECT_EQ(m.region_at_anat({x, y, f - 0.3}), Region::kCortical) << x << "," << y;
      EXPECT_EQ(m.region_at_anat({x, y, g + 0.3}), Region::kCortical) << x << "," << y;
      EXPECT_EQ(m.region_at_anat({x, y, g - 0.5}), Region::kFlavum) << x << "," << y;
      if (m.lamina_thickness_mm(x, y) > 3.0) {
        EXPECT_EQ(m.region_at_anat({x, y, 0.5 * (f + g)}), Region::kCancellous) << x << "," << y;
      }
    }
  }
  EXPECT_GT(n, 100);
  EXPECT_EQ(m.region_at_anat({0, 0, -5}), Region::kCanal);
  EXPECT_EQ(m.region_at_anat({0, 0, -31}), Region::kCancellous);  // vertebral body
  EXPECT_EQ(m.region_at_anat({0, 0, 15}), Region::kCancellous);   // spinous process
  EXPECT_EQ(m.region_at_anat({-29, 0, 26}), Region::kAir);
  for (const auto& b : m.ball_centres_image_mm()) EXPECT_EQ(m.region_at_image(b), Region::kBall);
}

void expect_voxels_match_ground_truth(const PhantomOptions& o, double cortical_min_hu,
                                      double ball_min_hu) {
  const PhantomModel m(o);
  const auto t0 = std::chrono::steady_clock::now();
  const imaging::Volume v = generate_phantom(m);
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  ::testing::Test::RecordProperty("generation_seconds", std::to_string(s));
  std::printf("phantom %ux%ux%u generated in %.2f s\n", m.dims()[0], m.dims()[1], m.dims()[2], s);
  ASSERT_EQ(v.dims(), m.dims());
  EXPECT_TRUE(v.T_image_voxel().isApprox(m.T_image_voxel(), 1e-12));
  int checked = 0;
  for (double x = 4.0; x <= 9.5; x += 0.75) {
    for (double y = -5.0; y <= 5.0; y += 0.75, ++checked) {
      const double f = m.upper_surface_z(x, y), g = m.lower_surface_z(x, y);
      const auto at = [&](double z) {
        return v.sample_trilinear(m.anat_to_image({x, y, z}), -5000);
      };
      EXPECT_LT(at(f + 1.0), 300.0) << "above upper surface at " << x << "," << y;
      EXPECT_GT(at(f - 0.5), cortical_min_hu) << "below upper surface at " << x << "," << y;
      EXPECT_GT(at(g + 0.5), cortical_min_hu) << "above lower surface at " << x << "," << y;
      EXPECT_LT(at(g - 1.2), 300.0) << "below lower surface at " << x << "," << y;
    }
  }
  EXPECT_GT(checked, 50);
  for (const auto& b : m.ball_centres_image_mm()) {
    EXPECT_GT(v.sample_trilinear(b, -5000), ball_min_hu) << b.transpose();
    // 1.5 mm from a ball centre is block plastic or tissue again.
    EXPECT_LT(v.sample_trilinear(b + Eigen::Vector3d(1.5, 0, 0), -5000), 500.0);
  }
  // Air outside, soft tissue inside.
  ASSERT_EQ(m.region_at_anat({0, 0, 25.5}), Region::kAir);
  EXPECT_LT(v.sample_trilinear(m.anat_to_image({0, 0, 25.5}), -5000), -800.0);
  EXPECT_GT(v.sample_trilinear(m.anat_to_image({0, 0, 25.5}), -5000), -1200.0);
  EXPECT_NEAR(v.sample_trilinear(m.anat_to_image({-20, 0, 10}), -5000), 40.0, 60.0);
}

TEST(Phantom, VoxelsMatchGroundTruthDefault) {
  expect_voxels_match_ground_truth(PhantomOptions{}, 900.0, 2000.0);
}

TEST(Phantom, VoxelsMatchGroundTruthObliqueAnisotropic) {
  // At 0.6 mm along one axis the 1 mm shell and ball lose contrast to partial volume.
  expect_voxels_match_ground_truth(oblique_anisotropic_options(), 700.0, 1000.0);
}

TEST(Phantom, RegistrationBlockIsAsymmetricWithThreeLayers) {
  const PhantomModel m;
  const auto& balls = m.ball_centres_marker_mm();
  std::vector<double> d;
  std::set<double> layers;
  for (std::size_t i = 0; i < 6; ++i) {
    layers.insert(balls[i].z());
    for (std::size_t j = i + 1; j < 6; ++j) d.push_back((balls[i] - balls[j]).norm());
  }
  EXPECT_EQ(layers.size(), 3u);
  std::sort(d.begin(), d.end());
  for (std::size_t i = 1; i < d.size(); ++i) EXPECT_GT(d[i] - d[i - 1], 0.3) << "ambiguous pattern";
  const auto img = m.ball_centres_image_mm();
  for (std::size_t i = 0; i < 6; ++i) {
    const Eigen::Vector4d p = m.T_image_markerR() * balls[i].homogeneous();
    EXPECT_LT((p.head<3>() - img[i]).norm(), 1e-12);
  }
  // The block stays inside the field of view and outside the default box.
  const imaging::Volume v = generate_phantom(small_options());
  const auto box = m.default_box();
  for (const auto& b : img) {
    const Eigen::Vector3d c = v.physical_to_index(b);
    for (int a = 0; a < 3; ++a) {
      EXPECT_GT(c[a], 3.0);
      EXPECT_LT(c[a], v.dims()[a] - 4.0);
    }
    EXPECT_FALSE(box.contains(b));
  }
}

TEST(Phantom, DefaultBoxEnclosesTheLaminaWithMargin) {
  const PhantomModel m;
  const auto box = m.default_box();
  ASSERT_NO_THROW(box.validate());
  EXPECT_TRUE(box.z_axis_image().isApprox(m.up_direction_image(), 1e-12));
  const auto& b = box.bounds_mm;
  for (double x = b[0]; x <= b[1]; x += 0.5) {
    for (double y = b[2]; y <= b[3]; y += 0.5) {
      ASSERT_TRUE(m.lamina_exists_at(x, y));
      EXPECT_GE(m.lower_surface_z(x, y) - b[4], 3.0);
      EXPECT_GE(b[5] - m.upper_surface_z(x, y), 3.0);
      EXPECT_TRUE(box.contains(m.anat_to_image({x, y, m.upper_surface_z(x, y)})));
      // Along each light's ray inside the box the only bone is the lamina.
      for (double z = b[4]; z <= b[5]; z += 0.1) {
        const Region r = m.region_at_anat({x, y, z});
        const bool bone = r == Region::kCortical || r == Region::kCancellous;
        const bool in_lamina = z >= m.lower_surface_z(x, y) && z <= m.upper_surface_z(x, y);
        EXPECT_EQ(bone, in_lamina) << x << "," << y << "," << z;
      }
    }
  }
}

TEST(Phantom, GroundTruthJsonReevaluatesTheSurfaces) {
  const PhantomModel m(oblique_anisotropic_options());
  const auto j = nlohmann::json::parse(m.ground_truth_json());
  const auto& p = j["lamina"]["params"];
  const double x = 5.3, y = -2.1;
  const double upper = p["zu0"].get<double>() - p["cx"].get<double>() * x * x -
                       p["cy"].get<double>() * y * y - p["sy"].get<double>() * y;
  const double t =
      p["t0"].get<double>() + p["ta"].get<double>() *
                                  std::sin(p["kx"].get<double>() * x + p["phase"].get<double>()) *
                                  std::cos(p["ky"].get<double>() * y);
  EXPECT_DOUBLE_EQ(upper, m.upper_surface_z(x, y));
  EXPECT_DOUBLE_EQ(upper - t, m.lower_surface_z(x, y));
  Eigen::Matrix4d T;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) T(r, c) = j["T_image_anat"][r][c].get<double>();
  EXPECT_EQ(T, m.T_image_anat());
  EXPECT_EQ(j["registration_block"]["balls"].size(), 6u);
  EXPECT_EQ(j["grid"]["dims"][2].get<std::uint32_t>(), m.dims()[2]);
  EXPECT_DOUBLE_EQ(j["lamina"]["cortical_thickness_mm"].get<double>(), 1.0);
}

TEST(Phantom, WritePhantomRoundTrips) {
  const std::string dir =
      ::testing::TempDir() + "/lamina_phantom_write_" + std::to_string(::getpid());
  fs::remove_all(dir);
  const PhantomOptions o = small_options();
  const PhantomFiles files = write_phantom(o, dir);
  const imaging::Volume loaded = load_volume(files.volume_path);
  EXPECT_EQ(loaded.checksum(), generate_phantom(o).checksum());
  const auto box = imaging::load_box_json(files.box_path);
  EXPECT_EQ(box.T_image_box, PhantomModel(o).default_box().T_image_box);
  std::ifstream gt(files.ground_truth_path);
  EXPECT_NO_THROW(nlohmann::json::parse(gt));
  const PhantomFiles gz = write_phantom(o, dir + "/gz", PhantomFormat::kNiftiGz);
  EXPECT_EQ(load_volume(gz.volume_path).checksum(), loaded.checksum());
  fs::remove_all(dir);
}

TEST(Phantom, RejectsBadOptions) {
  PhantomOptions o;
  o.spacing_mm.y() = 0.0;
  EXPECT_THROW(PhantomModel{o}, lamina::core::InvalidArgument);
  o = PhantomOptions{};
  o.direction(0, 1) = 0.2;
  EXPECT_THROW(PhantomModel{o}, lamina::core::InvalidArgument);
  o = PhantomOptions{};
  o.supersampling = 0;
  EXPECT_THROW(PhantomModel{o}, lamina::core::InvalidArgument);
  EXPECT_TRUE(parse_spacing_mm("0.3").isApprox(Eigen::Vector3d::Constant(0.3)));
  EXPECT_TRUE(parse_spacing_mm("0.3,0.4,1").isApprox(Eigen::Vector3d(0.3, 0.4, 1.0)));
  EXPECT_THROW(parse_spacing_mm("0.3,x,1"), lamina::core::InvalidArgument);
  EXPECT_THROW(parse_spacing_mm("0.3,0.4"), lamina::core::InvalidArgument);
  EXPECT_THROW(parse_spacing_mm("-1"), lamina::core::InvalidArgument);
}

TEST(Phantom, MetalStreaksChangeOnlyTheNeighbourhoodOfBalls) {
  PhantomOptions o = small_options();
  const auto clean = generate_phantom(o);
  o.metal_streaks = true;
  const auto streaked = generate_phantom(o);
  EXPECT_NE(clean.checksum(), streaked.checksum());
  const PhantomModel m(o);
  // Far from the block (the canal) nothing changes.
  const Eigen::Vector3d c = clean.physical_to_index(m.anat_to_image({0, 0, -5}));
  const auto i = static_cast<std::uint32_t>(c.x()), j = static_cast<std::uint32_t>(c.y()),
             k = static_cast<std::uint32_t>(c.z());
  EXPECT_EQ(clean(i, j, k), streaked(i, j, k));
}

}  // namespace
}  // namespace lamina::volume
