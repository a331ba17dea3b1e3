// The lab's robot registration for every whole-run test (bench_run.hpp: bench_robot_record):
// measured here once per ctest run, by touch, on the bench's world at the Vicra's noise, and
// kept as the base marker record the other runs register from (ctest fixture bench_record).
#include <gtest/gtest.h>

#include <filesystem>
#include <iostream>

#include <nlohmann/json.hpp>

#include "bench_run.hpp"
#include "process.hpp"

using namespace lamina::testing;

TEST(BenchRecord, TheLabRegistersTheRobotOnceByTouch) {
  const BenchScene scene = make_bench_scene(temp_dir("bench-record"));
  std::string path;
  try {
    path = bench_robot_record(scene, /*measure_again=*/true);
  } catch (const std::exception& e) {
    FAIL() << e.what();
  }
  const auto record = nlohmann::json::parse(read_file(path));
  EXPECT_EQ(record.at("tool_id"), "M_RB");
  // The touches calibrated the bit too: later runs plan with it (no fixed TCP anywhere).
  ASSERT_TRUE(record.contains("bit_ball_centre_flange_mm")) << record.dump(1);
  const auto registration = nlohmann::json::parse(
      read_file(std::filesystem::path(path).parent_path() / "robot_registration.json"));
  EXPECT_TRUE(registration.at("valid").get<bool>());
  EXPECT_EQ(registration.at("tracker_robot_method"), "probe_touch");
  // The registration's own figures (its refusal limits are the component's); printed for the log.
  std::cout << "bench record " << path << ": FRE tracker-robot "
            << registration.at("fre_tracker_robot_mm") << " mm, TRE at the target "
            << registration.at("tre_tracker_robot_mm") << " mm" << std::endl;
}
