// Live pivot calibration on a stream like the tracker's: the probe M_P swept around a divot at
// 20 Hz for 15 s (as the NDI simulator's pivot motion), with Vicra-like noise; refused when the
// sweep is too small, when the tip slides, or when the tool only spins about its own axis.
#include <gtest/gtest.h>

#include <cstdio>
#include <cmath>
#include <random>

#include "lamina/registration/live_pivot.hpp"

namespace lamina::registration {
namespace {

constexpr double kPi = 3.14159265358979323846;
const Eigen::Vector3d kTipInProbe(0.0, 0.0, -160.0);  // the probe tip, 160 mm from M_P's origin
const Eigen::Vector3d kDivotInN(20.0, 10.0, -60.0);   // the divot, relative to the base marker

struct Sweep {
  double cone_deg = 25;    // how far the probe leans from the divot's axis
  double seconds = 15;     // at 20 Hz
  double noise_mm = 0.25;  // 3-D RMS of the marker position (Polaris Vicra)
  double slide_mm = 0;     // the tip's drift over the whole sweep
  bool spin_only = false;  // rotating about the probe's own axis, no lean
};

LivePivot stream(const Sweep& s, LivePivotOptions options = {}) {
  LivePivot live(options);
  std::mt19937_64 rng(7);
  std::normal_distribution<double> noise(0.0, s.noise_mm / std::sqrt(3.0));
  const int n = static_cast<int>(s.seconds * 20);
  for (int i = 0; i < n; ++i) {
    const double t = i / 20.0;
    const double phase = 2 * kPi * t / 6.0;  // one turn of the cone in 6 s
    Eigen::Matrix3d R;
    if (s.spin_only) {
      R = Eigen::AngleAxisd(phase, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    } else {
      const double lean = s.cone_deg * kPi / 180 * (0.6 + 0.4 * std::sin(0.7 * phase));
      const Eigen::Vector3d axis(std::cos(phase), std::sin(phase), 0);
      R = Eigen::AngleAxisd(lean, axis).toRotationMatrix() *
          Eigen::AngleAxisd(0.3 * std::sin(2.3 * phase), Eigen::Vector3d::UnitZ())
              .toRotationMatrix();
    }
    const Eigen::Vector3d divot = kDivotInN + Eigen::Vector3d(s.slide_mm * i / n, 0, 0);
    ToolPoseSample p;
    p.R_ref_tool = R;
    p.p_tool_in_ref_mm =
        divot - R * kTipInProbe + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
    live.add(p);
  }
  return live;
}

TEST(LivePivot, A15SecondSweepIsCalibratedFromItsMostDiversePoses) {
  const auto live = stream({});
  const auto r = live.finish();
  ASSERT_TRUE(r.accepted) << r.refusal;
  EXPECT_EQ(r.poses_seen, 300u);
  EXPECT_GE(r.poses_used, 6u);
  EXPECT_LE(r.poses_used, 24u);
  // 0.25 mm noise on 24 well spread poses: the tip to a few tenths of a millimetre.
  EXPECT_LT((r.calibration.t_tool_tip_mm - kTipInProbe).norm(), 0.4);
  EXPECT_LT((r.calibration.pivot_in_ref_mm - kDivotInN).norm(), 0.4);
  EXPECT_LT(r.calibration.residual_rms_mm, 0.5);
  // The chosen poses are at least the set's minimum angle apart.
  EXPECT_GE(r.calibration.diversity.min_pair_angle_deg, 5.0);
  // Its predicted precision is what the error shows: a tenth of a millimetre or so.
  EXPECT_GT(r.tip_sd_mm, 0.02);
  EXPECT_LT(r.tip_sd_mm, 0.25);
  std::printf("live pivot: %zu of %zu poses, tip error %.3f mm, predicted sd %.3f mm\n",
              r.poses_used, r.poses_seen, (r.calibration.t_tool_tip_mm - kTipInProbe).norm(),
              r.tip_sd_mm);
}

// Tilts of 5, 10, ... 25 degrees in each of four directions about the divot: spaced by angle
// alone, the subset would hold 20 and 25 degrees the same way (J ~ 0.95 by Eq. 3, above 0.9);
// the subset chosen passes the check calibrate_pivot holds it to, so the sweep is accepted.
TEST(LivePivot, TheSubsetPassesTheJaccardCheckAngleSpacingAloneWouldFail) {
  LivePivot live;
  const std::vector<Eigen::Vector3d> axes{Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(0, 1, 0),
                                          Eigen::Vector3d(-1, 0, 0), Eigen::Vector3d(0, -1, 0)};
  for (const auto& axis : axes) {
    for (int k = 1; k <= 5; ++k) {
      ToolPoseSample p;
      p.R_ref_tool = Eigen::AngleAxisd(5.0 * k * kPi / 180.0, axis).toRotationMatrix();
      p.p_tool_in_ref_mm = kDivotInN - p.R_ref_tool * kTipInProbe;
      live.add(p);
    }
  }
  std::vector<ToolPoseSample> subset;
  for (std::size_t i : live.diverse_subset()) subset.push_back(live.poses()[i]);
  ASSERT_GE(subset.size(), 6u);
  EXPECT_LE(assess_pose_diversity(subset, {}).max_jaccard, 0.9);
  const auto r = live.finish();
  ASSERT_TRUE(r.accepted) << r.refusal;
  EXPECT_LT((r.calibration.t_tool_tip_mm - kTipInProbe).norm(), 1e-6);
}

// A diversity refusal tells the surgeon to move the tool more or differently.
bool says_move_differently(const std::string& refusal) {
  return refusal.find("pivot the tool further") != std::string::npos ||
         refusal.find("tilt the tool differently") != std::string::npos ||
         refusal.find("rotate about more than one axis") != std::string::npos;
}

TEST(LivePivot, TooSmallASweepIsRefusedSayingWhatToDo) {
  Sweep s;
  s.cone_deg = 3;
  auto r = stream(s).finish();
  ASSERT_FALSE(r.accepted);
  EXPECT_TRUE(says_move_differently(r.refusal)) << r.refusal;
  // Held still: nothing to choose from.
  s.cone_deg = 0;
  s.spin_only = false;
  LivePivotOptions o;
  r = stream(s, o).finish();
  ASSERT_FALSE(r.accepted);
  EXPECT_TRUE(says_move_differently(r.refusal)) << r.refusal;
}

TEST(LivePivot, ATipSlidingInTheDivotIsRefusedByItsResidual) {
  Sweep s;
  s.slide_mm = 6;
  const auto r = stream(s).finish();
  ASSERT_FALSE(r.accepted);
  EXPECT_NE(r.refusal.find("did not stay on one point"), std::string::npos) << r.refusal;
}

TEST(LivePivot, SpinningAboutTheProbesOwnAxisIsRefused) {
  Sweep s;
  s.spin_only = true;
  const auto r = stream(s).finish();
  ASSERT_FALSE(r.accepted);  // the tip is unobservable along the spin axis
  EXPECT_TRUE(says_move_differently(r.refusal)) << r.refusal;
}

TEST(LivePivot, NoPosesIsARefusalNotACrash) {
  const auto r = LivePivot().finish();
  EXPECT_FALSE(r.accepted);
  EXPECT_EQ(r.poses_seen, 0u);
  EXPECT_FALSE(r.refusal.empty());
}

}  // namespace
}  // namespace lamina::registration
