// `lamina roi` as a function: the JSON summary, the mesh file, and exit code 2 with one
// "error: ..." line for bad input.
#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>
#include <sstream>

#include <nlohmann/json.hpp>

#include "lamina/imaging/phantom.hpp"
#include "lamina/roi/commands.hpp"

namespace {

std::string temp_dir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("lamina-roi-cmd-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

lamina::imaging::PhantomOptions small_phantom() {
  lamina::imaging::PhantomOptions o;
  o.spacing_mm = Eigen::Vector3d::Constant(0.4);
  o.fov_mm = Eigen::Vector3d(36, 36, 36);
  o.noise_sigma_hu = 0;
  return o;
}

// Stands in for lamina::volume::load_volume (a component the roi library may not link): the
// phantom for "phantom", an error naming the path otherwise.
lamina::imaging::Volume fake_loader(const std::string& path) {
  if (path == "phantom") return lamina::imaging::generate_phantom(small_phantom());
  throw std::runtime_error("cannot read volume '" + path + "'");
}

}  // namespace

TEST(RoiCommand, WritesTheMeshAndPrintsTheSummary) {
  const auto dir = temp_dir("ok");
  const lamina::imaging::PhantomModel model(small_phantom());
  lamina::imaging::save_box_json(model.default_box(), dir + "/box.json");
  std::ostringstream out, err;
  const int rc = lamina::roi::run_roi_command("phantom", dir + "/box.json", dir + "/lamina.ply", {},
                                              out, err, fake_loader);
  ASSERT_EQ(rc, 0) << err.str();
  EXPECT_TRUE(err.str().empty());
  const auto j = nlohmann::json::parse(out.str());
  EXPECT_GT(j.at("triangles").get<int>(), 1000);
  EXPECT_GT(j.at("vertices").get<int>(), 500);
  EXPECT_EQ(j.at("box_id"), "lamina");
  EXPECT_DOUBLE_EQ(j.at("isovalue").get<double>(), 840.0);
  for (const char* stage : {"crop_fill", "median", "isosurface", "total"}) {
    EXPECT_GE(j.at("timings_ms").at(stage).get<double>(), 0.0) << stage;
  }
  // The mesh lies within the box: its bounds are inside the box's image-space hull.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  for (const auto& c : model.default_box().corners_image_mm()) {
    lo = lo.cwiseMin(c);
    hi = hi.cwiseMax(c);
  }
  for (int a = 0; a < 3; ++a) {
    EXPECT_GE(j["bounds_mm"]["min"][a].get<double>(), lo[a] - 0.5);
    EXPECT_LE(j["bounds_mm"]["max"][a].get<double>(), hi[a] + 0.5);
  }
  EXPECT_GT(std::filesystem::file_size(dir + "/lamina.ply"), 10000u);
}

TEST(RoiCommand, BadInputIsOneErrorLineAndExitTwo) {
  const auto dir = temp_dir("bad");
  const lamina::imaging::PhantomModel model(small_phantom());
  lamina::imaging::save_box_json(model.default_box(), dir + "/box.json");
  auto far = model.default_box();
  far.T_image_box(0, 3) += 500.0;
  lamina::imaging::save_box_json(far, dir + "/far.json");
  struct Case {
    std::string volume, box, out, expect;
  };
  const Case cases[] = {
      {"phantom", dir + "/box.json", dir + "/mesh.obj", "unknown mesh extension"},
      {"phantom", dir + "/missing.json", dir + "/mesh.stl", "missing.json"},
      {"nowhere.nrrd", dir + "/box.json", dir + "/mesh.stl", "nowhere.nrrd"},
      {"phantom", dir + "/far.json", dir + "/mesh.stl", "outside the volume"},
  };
  for (const auto& c : cases) {
    std::ostringstream out, err;
    EXPECT_EQ(lamina::roi::run_roi_command(c.volume, c.box, c.out, {}, out, err, fake_loader), 2)
        << c.expect;
    const std::string e = err.str();
    EXPECT_EQ(e.rfind("error: ", 0), 0u) << e;
    EXPECT_EQ(std::count(e.begin(), e.end(), '\n'), 1) << e;
    EXPECT_NE(e.find(c.expect), std::string::npos) << e;
    EXPECT_TRUE(out.str().empty());
  }
  // A window whose isoline is above every voxel: nothing to write, said so.
  lamina::roi::RoiOptions high;
  high.window = {30000, 100};
  std::ostringstream out, err;
  EXPECT_EQ(lamina::roi::run_roi_command("phantom", dir + "/box.json", dir + "/m.stl", high, out,
                                         err, fake_loader),
            2);
  EXPECT_NE(err.str().find("no surface"), std::string::npos) << err.str();
}
