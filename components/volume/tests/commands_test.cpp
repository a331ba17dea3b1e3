#include "lamina/volume/commands.hpp"
#include "lamina/volume/volume_io.hpp"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <sstream>

namespace lamina::volume {
namespace {
namespace fs = std::filesystem;

TEST(Commands, PhantomThenInfo) {
  const std::string dir = ::testing::TempDir() + "/lamina_cmd_" + std::to_string(::getpid());
  fs::remove_all(dir);
  PhantomOptions o;
  o.spacing_mm = Eigen::Vector3d(0.5, 0.6, 0.7);
  std::ostringstream out, err;
  ASSERT_EQ(run_phantom_command(o, dir, out, err), 0) << err.str();
  const auto summary = nlohmann::json::parse(out.str());
  const std::string volume_path = summary["volume"];

  std::ostringstream info_out, info_err;
  ASSERT_EQ(run_info_command(volume_path, info_out, info_err), 0) << info_err.str();
  const auto j = nlohmann::json::parse(info_out.str());
  const PhantomModel m(o);
  EXPECT_EQ(j["dims"][0].get<std::uint32_t>(), m.dims()[0]);
  EXPECT_EQ(j["dims"][2].get<std::uint32_t>(), m.dims()[2]);
  EXPECT_DOUBLE_EQ(j["spacing_mm"][1].get<double>(), 0.6);
  EXPECT_NEAR(j["origin_mm"][0].get<double>(), m.origin_mm().x(), 1e-9);
  EXPECT_EQ(j["checksum"], generate_phantom(o).checksum());
  EXPECT_EQ(j["intensity_range"]["min"].get<int>(), generate_phantom(o).intensity_range().min);
  EXPECT_GE(j["intensity_range"]["max"].get<int>(), 2000);  // the steel balls
  EXPECT_EQ(j["pixel_type"], "int16");
  EXPECT_EQ(j["source_pixel_type"], "short");
  EXPECT_EQ(j["direction"].size(), 3u);
  EXPECT_TRUE(info_err.str().empty()) << info_err.str();
  fs::remove_all(dir);
}

TEST(Commands, InfoOnBadInputIsOneErrorLine) {
  std::ostringstream out, err;
  EXPECT_NE(run_info_command("/nonexistent/volume.nrrd", out, err), 0);
  EXPECT_TRUE(out.str().empty());
  const std::string e = err.str();
  EXPECT_EQ(e.rfind("error: ", 0), 0u) << e;
  EXPECT_EQ(std::count(e.begin(), e.end(), '\n'), 1) << e;
  EXPECT_NE(e.find("/nonexistent/volume.nrrd"), std::string::npos);
}

TEST(Commands, PhantomWithBadOptionsFails) {
  PhantomOptions o;
  o.noise_sigma_hu = -1;
  std::ostringstream out, err;
  EXPECT_NE(run_phantom_command(o, ::testing::TempDir() + "/never", out, err), 0);
  EXPECT_EQ(err.str().rfind("error: ", 0), 0u) << err.str();
}

}  // namespace
}  // namespace lamina::volume
