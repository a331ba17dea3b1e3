// The main job as a user runs it: `scripts/demo` on the embedded phantom must execute the plan
// on the simulated arm and write a report whose figures are within the bounds a surgeon would
// accept for M = 1 mm. The tracker is noisy (0.25 mm per marker), so each run registers a little
// differently and the whole margin map shifts by a few hundredths (seen: mean 1.048 and 1.116
// mm); the bounds are those of the registration's accuracy (predicted TRE ~0.5 mm): the mean
// within [M - 0.1, M + 0.3], 95 % of positions above M - 0.2, none below M - 0.35; the FRE
// under 0.1 mm; every velocity law of the sweep completed.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>

#include <nlohmann/json.hpp>

#include "process.hpp"

using namespace std::chrono_literals;
using lamina::testing::ChildProcess;

TEST(Demo, ExecutesThePlanAndTheReportIsWithinBounds) {
  const auto dir = lamina::testing::temp_dir("demo");
  ChildProcess demo(
      {"/bin/bash", std::string(LAMINA_SOURCE_DIR) + "/scripts/demo", "--out", dir + "/demo"},
      dir + "/demo.log");
  const auto rc = demo.wait(300s);
  ASSERT_TRUE(rc.has_value()) << "the demo did not finish in 5 minutes";
  ASSERT_EQ(*rc, 0) << demo.log();
  const auto r =
      nlohmann::json::parse(lamina::testing::read_file(dir + "/demo/report/report.json"));
  EXPECT_EQ(r.at("execution").at("state").get<std::string>(), "completed");
  const auto& m = r.at("margin_mm");
  const double target = m.at("target").get<double>();
  EXPECT_GT(m.at("positions").get<int>(), 500);
  EXPECT_GE(m.at("mean").get<double>(), target - 0.1);
  EXPECT_LE(m.at("mean").get<double>(), target + 0.3);
  EXPECT_GE(m.at("p05").get<double>(), target - 0.2);
  EXPECT_GE(m.at("min").get<double>(), target - 0.35)
      << "bone much thinner than the margin somewhere";
  EXPECT_LT(m.at("sd").get<double>(), 0.2);
  EXPECT_LT(r.at("registration").at("fre_image_tracker_mm").get<double>(), 0.1);
  EXPECT_GT(r.at("force_n").at("samples").get<int>(), 1000);
  for (const auto& run : r.at("sweep").at("runs"))
    EXPECT_TRUE(run.at("completed").get<bool>()) << run.dump();
  for (const char* png :
       {"margin_map.png", "force.png", "force_sweep.png", "speed_force.png", "layers.png"}) {
    EXPECT_GT(std::filesystem::file_size(dir + "/demo/report/" + png), 5000u) << png;
  }
}
