// `lamina roi` as the user runs it: the real executable on a phantom written by `lamina phantom`,
// options parsed, a mesh that reads back in the right place; bad input exits 2 with one line.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "lamina/imaging/bounding_box.hpp"
#include "lamina/roi/mesh.hpp"
#include "process.hpp"

using namespace std::chrono_literals;
using lamina::testing::ChildProcess;

TEST(RoiCli, PhantomToMeshWithEveryOption) {
  const auto dir = lamina::testing::temp_dir("roi-cli");
  ChildProcess phantom(
      {LAMINA_EXE, "phantom", "--out", dir + "/ph", "--spacing", "0.5", "--noise", "0"},
      dir + "/phantom.log");
  ASSERT_EQ(phantom.wait(120s), 0) << phantom.log();
  ChildProcess roi(
      {LAMINA_EXE, "roi", dir + "/ph/phantom.nrrd", "--box", dir + "/ph/box.json", "--out",
       dir + "/lamina.vtp", "--window", "690", "900", "--isoline", "170", "--fill", "-1000"},
      dir + "/roi.log");
  ASSERT_EQ(roi.wait(120s), 0) << roi.log();
  const auto j = nlohmann::json::parse(roi.log());
  EXPECT_EQ(j.at("fill_value").get<int>(), -1000);
  EXPECT_DOUBLE_EQ(j.at("isovalue").get<double>(), 840.0);
  const auto mesh = lamina::roi::load_mesh(dir + "/lamina.vtp");
  EXPECT_EQ(mesh.triangle_count(), j.at("triangles").get<std::size_t>());
  // Every vertex lies in the box (to half a voxel): the file is in the volume's physical space.
  const auto box = lamina::imaging::load_box_json(dir + "/ph/box.json");
  auto grown = box;
  for (int a = 0; a < 3; ++a) {
    grown.bounds_mm[2 * a] -= 0.5;
    grown.bounds_mm[2 * a + 1] += 0.5;
  }
  const lamina::imaging::BoxMembership inside(grown);
  for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
    const Eigen::Vector3d p(mesh.vertices_mm[3 * v], mesh.vertices_mm[3 * v + 1],
                            mesh.vertices_mm[3 * v + 2]);
    ASSERT_TRUE(inside.contains(p))
        << "vertex " << v << " at " << p.transpose() << " is outside the box";
  }
}

TEST(RoiCli, BadInputExitsTwoWithOneErrorLine) {
  const auto dir = lamina::testing::temp_dir("roi-cli-bad");
  ChildProcess roi({LAMINA_EXE, "roi", dir + "/missing.nrrd", "--box", dir + "/box.json", "--out",
                    dir + "/m.obj"},
                   dir + "/roi.log");
  ASSERT_EQ(roi.wait(30s), 2) << roi.log();
  const auto log = roi.log();
  EXPECT_EQ(log.rfind("error: ", 0), 0u) << log;
  EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 1) << log;
}
