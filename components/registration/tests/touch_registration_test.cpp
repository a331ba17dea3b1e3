// The touch registration on a simulated tour: the arm moves between stations and dwells, the
// probe approaches after the arm stops and rests on the burr with a Vicra's scatter.
#include "lamina/registration/touch_registration.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "lamina/core/errors.hpp"

namespace lamina::registration {
namespace {

constexpr std::int64_t kMs = 1000000;

struct Tour {
  std::vector<Eigen::Vector3d> stations_robot_mm = {
      {-445, -140, 228}, {-531, -127, 222}, {-544, -65, 279}, {-506, -115, 275},
      {-455, -72, 221},  {-467, -76, 250},  {-485, -82, 272}, {-480, -149, 223}};
  Eigen::Isometry3d T_robot_tracker = Eigen::Isometry3d::Identity();
  double noise_mm = 0.37;  // per frame, 3-D RMS (the probe relative to M_B)
  double dwell_s = 3.0;
  double move_s = 2.0;
  int off_burr_station = -1;  // the probe rests 4 mm beside the burr there
  double off_mm = 4.0;
  int untouched_station = -1;  // the probe never settles there
  unsigned seed = 1;
  // The tool tilted this far at the stations (about an axis turned 135 degrees from one to the
  // next, as the planner's tour does), and the bit's true ball centre this far (flange frame)
  // from where the program's TCP puts it.
  double tilt_deg = 0;
  Eigen::Vector3d bit_error_flange_mm = Eigen::Vector3d::Zero();

  Eigen::Matrix3d rotation(std::size_t s) const {
    const Eigen::Matrix3d down =
        Eigen::AngleAxisd(3.14159265358979, Eigen::Vector3d::UnitY()).toRotationMatrix();
    const double phi = 135.0 * static_cast<double>(s) * 3.14159265358979 / 180.0;
    return Eigen::AngleAxisd(tilt_deg * 3.14159265358979 / 180.0,
                             Eigen::Vector3d(std::cos(phi), std::sin(phi), 0))
               .toRotationMatrix() *
           down;
  }

  Tour() {
    T_robot_tracker.linear() =
        Eigen::AngleAxisd(0.7, Eigen::Vector3d(0.2, -0.4, 1).normalized()).toRotationMatrix();
    T_robot_tracker.translation() = Eigen::Vector3d(-300, 1200, 400);
  }

  void feed(TouchRegistration& reg) const {
    std::mt19937 rng(seed);
    std::normal_distribution<double> axis(0, noise_mm / std::sqrt(3.0));
    const Eigen::Isometry3d T_tracker_robot = T_robot_tracker.inverse();
    std::int64_t t = 0;
    Eigen::Vector3d at = stations_robot_mm.front() + Eigen::Vector3d(0, 0, 40);
    // The arm stands at home first, not in a program: no station whatever the probe does.
    Eigen::Matrix3d R = rotation(0);
    for (int k = 0; k < 2000; ++k, t += 2 * kMs) reg.add_robot({t, at, R, 0.0, false});
    for (std::size_t s = 0; s < stations_robot_mm.size(); ++s) {
      const Eigen::Vector3d from = at, to = stations_robot_mm[s];
      R = rotation(s);
      const auto move_ticks = static_cast<int>(move_s * 500);
      for (int k = 0; k < move_ticks; ++k, t += 2 * kMs) {
        const double u = (k + 1.0) / move_ticks;
        reg.add_robot({t, from + u * (to - from), R, (to - from).norm() / move_s, true});
        if (k % 25 == 0)  // the probe held away, moving with the surgeon's hand
          reg.add_probe({t, T_tracker_robot * (to + Eigen::Vector3d(60 - 30 * u, 20, 10))});
      }
      at = to;
      const auto dwell_ticks = static_cast<int>(dwell_s * 500);
      for (int k = 0; k < dwell_ticks; ++k, t += 2 * kMs) {
        reg.add_robot({t, to, R, 0.0, true});
        if (k % 25 != 0) continue;  // 20 Hz
        const double since = k / 500.0;
        Eigen::Vector3d truth = T_tracker_robot * (to + R * bit_error_flange_mm);
        if (static_cast<int>(s) == off_burr_station) truth += Eigen::Vector3d(off_mm, 0, 0);
        Eigen::Vector3d p;
        if (since < 1.0 || static_cast<int>(s) == untouched_station)  // approaching
          p = truth + Eigen::Vector3d(30 * (1 - since), 15 * std::sin(9 * since), 5);
        else
          p = truth + Eigen::Vector3d(axis(rng), axis(rng), axis(rng));
        reg.add_probe({t, p});
      }
    }
    for (int k = 0; k < 1000; ++k, t += 2 * kMs) reg.add_robot({t, at, R, 0.0, false});
  }
};

TEST(TouchRegistration, RecoversTheTransformFromEightTouchedStations) {
  Tour tour;
  TouchRegistration reg;
  tour.feed(reg);
  const auto r = reg.finish();
  ASSERT_TRUE(r.accepted) << r.refusal;
  ASSERT_EQ(r.stations.size(), 8u);
  EXPECT_EQ(r.stops_without_touch, 0u);
  // A mean over ~10 frames at 0.37 mm: each station ~0.12 mm; the fit's error at the centre of
  // the stations far below that.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& s : tour.stations_robot_mm) centre += s / 8.0;
  const Eigen::Vector3d c_tracker = tour.T_robot_tracker.inverse() * centre;
  EXPECT_LT((r.T_robot_tracker * c_tracker - centre).norm(), 0.15);
  EXPECT_LT(r.fre_mm, 0.3);
  EXPECT_GT(r.fre_mm, 0.0);
  for (const auto& s : r.stations) {
    EXPECT_GE(s.probe_frames, 5u);
    EXPECT_GE(s.robot_still_s, 2.9);
  }
}

TEST(TouchRegistration, OneOrientationRegistersButLeavesTheBitUncalibratedSayingWhy) {
  Tour tour;
  TouchRegistration reg;
  tour.feed(reg);
  const auto r = reg.finish();
  ASSERT_TRUE(r.accepted) << r.refusal;
  EXPECT_FALSE(r.bit_calibrated);
  EXPECT_NE(r.bit_refusal.find("tour_tilt_deg"), std::string::npos) << r.bit_refusal;
}

TEST(TouchRegistration, TiltedStationsFindTheBitsOffsetWithTheTransform) {
  Tour tour;
  tour.tilt_deg = 20;
  tour.bit_error_flange_mm =
      Eigen::Vector3d(0.2, -0.15, 0.4);  // the bench's bit against its drawing
  Eigen::Vector3d sum_error = Eigen::Vector3d::Zero();
  double sum_sq = 0, sum_sd = 0;
  const int trials = 40;
  for (int k = 0; k < trials; ++k) {
    tour.seed = 100 + k;
    TouchRegistration reg;
    tour.feed(reg);
    const auto r = reg.finish();
    ASSERT_TRUE(r.accepted) << r.refusal;
    ASSERT_TRUE(r.bit_calibrated) << r.bit_refusal;
    EXPECT_NEAR(r.tilt_spread_deg, 40.0, 1.0);
    const Eigen::Vector3d e = r.bit_correction_flange_mm - tour.bit_error_flange_mm;
    sum_error += e / trials;
    sum_sq += e.squaredNorm() / trials;
    sum_sd += r.bit_sd_mm / trials;
    // The transform is the true one: the bit's offset did not leak into it.
    const Eigen::Vector3d c(-490, -100, 250);
    EXPECT_LT((r.T_robot_tracker * (tour.T_robot_tracker.inverse() * c) - c).norm(), 0.5);
  }
  // Unbiased, and as uncertain as the fit predicts: the RMS error over the trials against the
  // predicted worst-direction sd (the RMS over three directions lies below sqrt(3) x it).
  EXPECT_LT(sum_error.norm(), 0.1) << sum_error.transpose();
  EXPECT_LT(std::sqrt(sum_sq), std::sqrt(3.0) * sum_sd);
  EXPECT_GT(std::sqrt(sum_sq), 0.3 * sum_sd);
  // Without the joint fit the same touches would leave 0.49 mm of the bit in the cut.
}

TEST(TouchRegistration, RefusesABitFarFromTheProgramsTcp) {
  Tour tour;
  tour.tilt_deg = 20;
  tour.bit_error_flange_mm = Eigen::Vector3d(0, 0, 4.0);  // a bit 4 mm longer than the drawing's
  TouchRegistration reg;
  tour.feed(reg);
  const auto r = reg.finish();
  ASSERT_FALSE(r.accepted);
  EXPECT_NE(r.refusal.find("check the bit"), std::string::npos) << r.refusal;
}

TEST(TouchRegistration, JointFitIsExactOnNoiseFreeStations) {
  std::vector<Eigen::Vector3d> tracker, robot;
  std::vector<Eigen::Matrix3d> rotations;
  Tour tour;
  tour.tilt_deg = 15;
  const Eigen::Vector3d delta(0.3, -0.2, 0.5);
  for (std::size_t s = 0; s < tour.stations_robot_mm.size(); ++s) {
    rotations.push_back(tour.rotation(s));
    robot.push_back(tour.stations_robot_mm[s]);
    tracker.push_back(tour.T_robot_tracker.inverse() * (robot.back() + rotations.back() * delta));
  }
  const auto f = fit_touches_with_bit(tracker, robot, rotations);
  EXPECT_TRUE(f.converged);
  EXPECT_LT((f.bit_correction_flange_mm - delta).norm(), 1e-6);
  EXPECT_LT((f.T_robot_tracker.matrix() - tour.T_robot_tracker.matrix()).cwiseAbs().maxCoeff(),
            1e-6);
  EXPECT_LT(f.fre_mm, 1e-6);
  // One orientation: the offset cannot be told from the translation.
  for (auto& R : rotations) R = tour.rotation(0);
  EXPECT_THROW(fit_touches_with_bit(tracker, robot, rotations), core::InvalidArgument);
}

TEST(TouchRegistration, RefusesATouchOffTheBurrNamingTheStation) {
  Tour tour;
  tour.off_burr_station = 4;
  TouchRegistration reg;
  tour.feed(reg);
  const auto r = reg.finish();
  ASSERT_FALSE(r.accepted);
  EXPECT_NE(r.refusal.find("station 5"), std::string::npos) << r.refusal;
  EXPECT_NE(r.refusal.find("not on the burr"), std::string::npos) << r.refusal;
}

TEST(TouchRegistration, AcceptsAnOffsetWithinTheTouchScatter) {
  Tour tour;
  tour.off_burr_station = 2;
  tour.off_mm = 0.5;  // within the touch's own scatter: accepted, FRE shows it
  TouchRegistration reg;
  tour.feed(reg);
  const auto r = reg.finish();
  EXPECT_TRUE(r.accepted) << r.refusal;
}

TEST(TouchRegistration, RefusesTooFewTouchedStationsSayingHowMany) {
  Tour tour;
  tour.stations_robot_mm.resize(6);
  tour.untouched_station = 3;
  TouchRegistration reg;
  tour.feed(reg);
  const auto r = reg.finish();
  ASSERT_FALSE(r.accepted);
  EXPECT_EQ(r.stations.size(), 5u);
  EXPECT_EQ(r.stops_without_touch, 1u);
  EXPECT_NE(r.refusal.find("5 touched stations, 6 needed"), std::string::npos) << r.refusal;
}

TEST(TouchRegistration, RefusesCollinearStations) {
  Tour tour;
  for (std::size_t k = 0; k < tour.stations_robot_mm.size(); ++k)
    tour.stations_robot_mm[k] = Eigen::Vector3d(-450 - 12.0 * k, -100, 250);
  TouchRegistration reg;
  tour.feed(reg);
  const auto r = reg.finish();
  ASSERT_FALSE(r.accepted);
  EXPECT_NE(r.refusal.find("cannot fix a transform"), std::string::npos) << r.refusal;
}

TEST(TouchRegistration, NothingCollectedIsARefusalNotACrash) {
  TouchRegistration reg;
  const auto r = reg.finish();
  EXPECT_FALSE(r.accepted);
  EXPECT_NE(r.refusal.find("no RobotState"), std::string::npos);
  TouchOptions bad;
  bad.probe_window_s = 2.0;
  EXPECT_THROW(TouchRegistration{bad}, core::InvalidArgument);
}

TEST(TouchRegistration, BallCentresFromTheTcpAndFromTheProbe) {
  // Tool pointing down (-z_R): the ball's centre is r_b above the tip.
  const Eigen::Vector3d rv(0, M_PI, 0);
  EXPECT_TRUE(
      ball_centre_from_tcp_mm({10, 20, 30}, rv, 1.5).isApprox(Eigen::Vector3d(10, 20, 31.5)));
  // A probe along its -z with its tip 160 mm out touches the ball: centre 1.5 mm beyond the tip.
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.translation() = Eigen::Vector3d(0, 0, 200);
  EXPECT_TRUE(
      ball_centre_from_probe_mm(T, {0, 0, -160}, 1.5).isApprox(Eigen::Vector3d(0, 0, 38.5)));
}

}  // namespace
}  // namespace lamina::registration
