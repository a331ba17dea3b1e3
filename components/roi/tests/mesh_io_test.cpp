// Mesh export: STL, PLY and VTP round-trip the vertices (to float precision) and triangles;
// an unknown extension, an empty mesh and an unwritable path are clear errors.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <fstream>

#include <Eigen/Geometry>

#include "lamina/core/errors.hpp"
#include "lamina/roi/isosurface.hpp"
#include "lamina/roi/mesh.hpp"

namespace {

std::string temp_dir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("lamina-roi-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

// A sphere of radius 5 voxels in an oblique, anisotropic volume.
lamina::imaging::Volume sphere_volume() {
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  lamina::imaging::Volume v({21, 21, 21}, Eigen::Vector3d(0.5, 0.7, 0.9),
                            Eigen::Vector3d(-3, 4, 10), R, std::int16_t{0});
  for (std::uint32_t k = 0; k < 21; ++k)
    for (std::uint32_t j = 0; j < 21; ++j)
      for (std::uint32_t i = 0; i < 21; ++i) {
        const double r = Eigen::Vector3d(i - 10.0, j - 10.0, k - 10.0).norm();
        v(i, j, k) = static_cast<std::int16_t>(r <= 5.0 ? 1000 : 0);
      }
  return v;
}

}  // namespace

TEST(Isosurface, VerticesAreInPhysicalCoordinates) {
  const auto v = sphere_volume();
  const auto mesh = lamina::roi::isosurface(v, 500.0);
  ASSERT_FALSE(mesh.empty());
  // Every vertex maps back to the sphere's boundary in index space: between the last voxel
  // inside (r <= 5) and the first outside, so 4.4 .. 6.1 voxels from the centre. A mapping that
  // ignored the direction or the spacing would put vertices millimetres away.
  const Eigen::Vector3d centre_index(10, 10, 10);
  for (std::size_t p = 0; p < mesh.vertex_count(); ++p) {
    const Eigen::Vector3d x(mesh.vertices_mm[3 * p], mesh.vertices_mm[3 * p + 1],
                            mesh.vertices_mm[3 * p + 2]);
    const double r = (v.physical_to_index(x) - centre_index).norm();
    ASSERT_GT(r, 4.4) << "vertex " << p;
    ASSERT_LT(r, 6.1) << "vertex " << p;
  }
  EXPECT_TRUE(lamina::roi::isosurface(v, 5000.0).empty());
  EXPECT_THROW(lamina::roi::isosurface(v, std::nan("")), lamina::core::InvalidArgument);
}

TEST(MeshIo, EveryFormatRoundTrips) {
  const auto mesh = lamina::roi::isosurface(sphere_volume(), 500.0);
  const auto dir = temp_dir("io");
  for (const char* ext : {".stl", ".ply", ".vtp", ".STL"}) {
    const std::string path = dir + "/mesh" + ext;
    lamina::roi::save_mesh(mesh, path);
    const auto back = lamina::roi::load_mesh(path);
    EXPECT_EQ(back.triangle_count(), mesh.triangle_count()) << ext;
    EXPECT_NEAR(back.area_mm2(), mesh.area_mm2(), 1e-3 * mesh.area_mm2()) << ext;
    const auto a = mesh.bounds(), b = back.bounds();
    EXPECT_LT((a.min_mm - b.min_mm).norm(), 1e-4) << ext;
    EXPECT_LT((a.max_mm - b.max_mm).norm(), 1e-4) << ext;
  }
  std::ifstream stl(dir + "/mesh.stl", std::ios::binary);
  std::string header(80, '\0');
  stl.read(header.data(), 80);
  EXPECT_EQ(header.rfind("SPACE=LPS", 0), 0u) << header;
}

TEST(MeshIo, BadRequestsAreClearErrors) {
  const auto mesh = lamina::roi::isosurface(sphere_volume(), 500.0);
  const auto dir = temp_dir("bad");
  try {
    lamina::roi::save_mesh(mesh, dir + "/mesh.obj");
    FAIL();
  } catch (const lamina::core::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("unknown extension '.obj'"), std::string::npos)
        << e.what();
  }
  EXPECT_THROW(lamina::roi::save_mesh(lamina::roi::Mesh{}, dir + "/empty.stl"),
               lamina::core::InvalidArgument);
  EXPECT_THROW(lamina::roi::save_mesh(mesh, dir + "/no/such/dir/mesh.ply"), std::runtime_error);
  EXPECT_THROW(lamina::roi::load_mesh(dir + "/missing.vtp"), std::runtime_error);
}
