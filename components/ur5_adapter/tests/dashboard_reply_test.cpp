#include "lamina/ur5/comm/line_framer.hpp"
#include "lamina/ur5/dashboard/dashboard_client.hpp"
#include "lamina/ur5/rt/rt_packet.hpp"

#include <gtest/gtest.h>

#include <string>

namespace lamina::ur5 {
namespace {

TEST(LineFramer, SplitsLinesAcrossChunksAndDropsOneTrailingCr) {
  comm::LineFramer f;
  ASSERT_TRUE(f.append("Robotmode: RUN"));
  EXPECT_FALSE(f.next().has_value());
  ASSERT_TRUE(f.append("NING\r\nStopped\n\n"));
  EXPECT_EQ(f.next().value(), "Robotmode: RUNNING");
  EXPECT_EQ(f.next().value(), "Stopped");
  EXPECT_EQ(f.next().value(), "");
  EXPECT_FALSE(f.next().has_value());
  EXPECT_EQ(f.buffered(), 0u);
}

TEST(LineFramer, AnOverlongPartialLineIsGarbage) {
  comm::LineFramer f;
  ASSERT_TRUE(f.append("ok\n"));
  EXPECT_FALSE(f.append(std::string(comm::LineFramer::kMaxLineBytes + 1, 'x')));
  EXPECT_FALSE(f.next().has_value());  // cleared, the complete line too: the stream is not trusted
  // Many complete lines are fine however long the chunk.
  std::string many;
  for (int i = 0; i < 20000; ++i) many += "Stopped\n";
  ASSERT_TRUE(f.append(many));
  int n = 0;
  while (f.next()) ++n;
  EXPECT_EQ(n, 20000);
}

TEST(DashboardReplies, ParsesTheModesAndRunningAndRefusesAnythingElse) {
  using namespace dashboard;
  EXPECT_EQ(parse_robot_mode_reply("Robotmode: RUNNING"), rt::robot_mode::kRunning);
  EXPECT_EQ(parse_robot_mode_reply("Robotmode: POWER_OFF"), rt::robot_mode::kPowerOff);
  EXPECT_EQ(parse_safety_mode_reply("Safetymode: PROTECTIVE_STOP"),
            rt::safety_mode::kProtectiveStop);
  EXPECT_EQ(parse_running_reply("Program running: true"), true);
  EXPECT_EQ(parse_running_reply("Program running: false"), false);
  for (const char* bad :
       {"", "Robotmode:", "Robotmode: running", "Robotmode: RUNNING ", "Safetymode: RUNNING",
        "robotmode: RUNNING", "Program running: yes", "Program running: true\r"}) {
    EXPECT_FALSE(parse_robot_mode_reply(bad).has_value()) << bad;
    EXPECT_FALSE(parse_running_reply(bad).has_value()) << bad;
  }
  EXPECT_FALSE(parse_safety_mode_reply("Safetymode: RUNNING").has_value());
}

}  // namespace
}  // namespace lamina::ur5
