// `lamina sample` as the user runs it: on the phantom written by `lamina phantom`, through the
// roi's fill and median, every light of the default box finds both surfaces (the outermost rays
// included), pairs.json and the picture are written; bad input exits 2 with one line.
#include <gtest/gtest.h>

#include <filesystem>

#include <nlohmann/json.hpp>

#include "process.hpp"

using namespace std::chrono_literals;
using lamina::testing::ChildProcess;

TEST(SampleCli, FilteredPhantomEveryLightHitsBothSurfaces) {
  const auto dir = lamina::testing::temp_dir("sample-cli");
  ChildProcess phantom({LAMINA_EXE, "phantom", "--out", dir + "/ph"}, dir + "/phantom.log");
  ASSERT_EQ(phantom.wait(120s), 0) << phantom.log();
  ChildProcess sample({LAMINA_EXE, "sample", dir + "/ph/phantom.nrrd", "--box",
                       dir + "/ph/box.json", "--out", dir + "/pairs.json"},
                      dir + "/sample.log");
  ASSERT_EQ(sample.wait(120s), 0) << sample.log();
  const auto summary = nlohmann::json::parse(sample.log());
  EXPECT_TRUE(summary.at("filtered").get<bool>());
  const auto lights = summary.at("lights").get<int>();
  EXPECT_EQ(summary.at("hits_upper").get<int>(), lights);
  EXPECT_EQ(summary.at("hits_lower").get<int>(), lights);
  EXPECT_GT(std::filesystem::file_size(dir + "/pairs.png"), 1000u);
  const auto pairs = nlohmann::json::parse(lamina::testing::read_file(dir + "/pairs.json"));
  EXPECT_EQ(pairs.at("cells").size(), static_cast<size_t>(lights));
  EXPECT_EQ(pairs.at("frame").get<std::string>().rfind("I", 0), 0u);
}

TEST(SampleCli, TooFewPointsIsAClearError) {
  const auto dir = lamina::testing::temp_dir("sample-cli-bad");
  ChildProcess phantom({LAMINA_EXE, "phantom", "--out", dir + "/ph", "--spacing", "0.6"},
                       dir + "/phantom.log");
  ASSERT_EQ(phantom.wait(120s), 0) << phantom.log();
  ChildProcess sample({LAMINA_EXE, "sample", dir + "/ph/phantom.nrrd", "--box",
                       dir + "/ph/box.json", "--out", dir + "/pairs.json", "--max-points", "3"},
                      dir + "/sample.log");
  ASSERT_EQ(sample.wait(60s), 2) << sample.log();
  EXPECT_NE(sample.log().find("at least 4"), std::string::npos) << sample.log();
}
