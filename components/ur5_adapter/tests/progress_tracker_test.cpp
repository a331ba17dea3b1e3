#include <gtest/gtest.h>

#include "lamina/ur5/control/progress_tracker.hpp"

using lamina::ur5::control::ProgressTracker;
namespace s = lamina::urscript;

TEST(ProgressTracker, AdvancesInOrderAndCompletesAtRest) {
  std::vector<s::MoveL> t(3);
  t[0].target.position_m = {0.0, 0.0, 0.0};
  t[1].target.position_m = {0.01, 0.0, 0.0};
  t[1].r_m = 0.001;
  t[2].target.position_m = {0.01, 0.01, 0.0};
  ProgressTracker tr(t, 2e-4, 1e-3);
  EXPECT_EQ(tr.current_waypoint(), 0u);
  EXPECT_FALSE(tr.update({0.05, 0.05, 0.0}, 0.01));  // far from everything
  EXPECT_TRUE(tr.update({0.0001, 0.0, 0.0}, 0.01));  // at waypoint 0
  EXPECT_EQ(tr.current_waypoint(), 1u);
  // Waypoint 2 is not skipped ahead of 1, even when the TCP happens to be near it.
  tr.update({0.01, 0.01, 0.0}, 0.0);
  EXPECT_EQ(tr.current_waypoint(), 1u);
  EXPECT_FALSE(tr.completed());
  tr.update({0.0095, 0.0, 0.0}, 0.01);  // within the blend radius of 1
  EXPECT_EQ(tr.current_waypoint(), 2u);
  tr.update({0.01, 0.01, 0.0}, 0.005);  // there but still moving
  EXPECT_FALSE(tr.completed());
  tr.update({0.01, 0.01, 0.0}, 0.0);
  EXPECT_TRUE(tr.completed());
}
