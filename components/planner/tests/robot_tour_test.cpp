#include "lamina/planner/robot_tour.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <vector>

#include <Eigen/Dense>
#include <Eigen/Geometry>

#include "lamina/core/errors.hpp"
#include "lamina/urscript/urscript.hpp"

namespace lamina::planner {
namespace {

std::vector<double> sorted_pair_distances(const std::vector<Eigen::Vector3d>& p) {
  std::vector<double> d;
  for (std::size_t i = 0; i < p.size(); ++i)
    for (std::size_t j = i + 1; j < p.size(); ++j) d.push_back((p[i] - p[j]).norm());
  std::sort(d.begin(), d.end());
  return d;
}

TEST(RobotTour, StationsAreAsymmetricNotCoplanarAndInsideTheRegion) {
  RobotTourOptions o;
  o.centre_robot_mm = Eigen::Vector3d::Zero();
  o.half_extent_mm = Eigen::Vector3d(100, 100, 100);  // the unit pattern x 100 mm
  for (unsigned n : {6u, 12u}) {
    o.stations = n;
    const auto tour = make_robot_tour(o, Eigen::Vector3d(0, 0, 180), 1.5);
    ASSERT_EQ(tour.stations_robot_mm.size(), n);
    const auto d = sorted_pair_distances(tour.stations_robot_mm);
    EXPECT_GE(d.front(), 50.0) << n;
    double min_gap = 1e9;
    for (std::size_t k = 1; k < d.size(); ++k) min_gap = std::min(min_gap, d[k] - d[k - 1]);
    EXPECT_GE(min_gap, n == 6 ? 5.0 : 0.8) << n << " stations: two distances nearly equal";
    // Not coplanar: the smallest singular value of the centred stations is well above zero.
    Eigen::MatrixXd A(n, 3);
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    for (const auto& p : tour.stations_robot_mm) mean += p / n;
    for (unsigned i = 0; i < n; ++i) A.row(i) = (tour.stations_robot_mm[i] - mean).transpose();
    EXPECT_GT(Eigen::JacobiSVD<Eigen::MatrixXd>(A).singularValues()(2), 50.0);
    for (const auto& p : tour.stations_robot_mm) EXPECT_LE(p.cwiseAbs().maxCoeff(), 100.0 + 1e-9);
  }
}

TEST(RobotTour, ProgramVisitsEveryStationAndStandsStillThere) {
  RobotTourOptions o;
  const auto tour = make_robot_tour(o, Eigen::Vector3d(0, 0, 180), 1.5);
  EXPECT_TRUE(tour.tcp_offset_mm.isApprox(Eigen::Vector3d(0, 0, 181.5)));
  const auto program = urscript::parse_program(tour.urscript);
  const auto moves = urscript::movel_targets(program);
  ASSERT_EQ(moves.size(), tour.stations_robot_mm.size());
  int sleeps = 0;
  for (const auto& s : program.statements)
    if (const auto* sl = std::get_if<urscript::Sleep>(&s)) {
      ++sleeps;
      EXPECT_DOUBLE_EQ(sl->seconds, o.dwell_s);
    }
  EXPECT_EQ(sleeps, static_cast<int>(moves.size()));
  for (std::size_t i = 0; i < moves.size(); ++i) {
    EXPECT_LT((moves[i].target.position_m * 1000.0 - tour.stations_robot_mm[i]).norm(), 1e-3);
    EXPECT_EQ(moves[i].r_m, 0.0) << "a blend into a station would not stop there";
    EXPECT_NEAR(moves[i].v_m_s * 1000.0, o.speed_mm_s, 1e-6);
  }
  // The tour's floor lies 10 mm under its lowest station.
  const auto clearances = tour_floor_clearances_mm(tour, o);
  EXPECT_NEAR(*std::min_element(clearances.begin(), clearances.end()), kTourFloorBelowRegionMm,
              1e-9);
}

TEST(RobotTour, EachStationTiltsTheBitByTheTiltInAnotherDirection) {
  RobotTourOptions o;  // 8 stations, 20 degrees
  const auto tour = make_robot_tour(o, Eigen::Vector3d(0, 0, 180), 1.5);
  const auto moves = urscript::movel_targets(urscript::parse_program(tour.urscript));
  ASSERT_EQ(moves.size(), 8u);
  ASSERT_EQ(tour.tool_rotvecs_rad.size(), 8u);
  std::vector<Eigen::Vector3d> leans;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < moves.size(); ++i) {
    const Eigen::Vector3d rv = moves[i].target.rotvec_rad;
    EXPECT_LT((rv - tour.tool_rotvecs_rad[i]).norm(), 1e-3) << i;
    const Eigen::Vector3d axis = Eigen::AngleAxisd(rv.norm(), rv.normalized()).matrix().col(2);
    // The tool's +z is 20 degrees from -up...
    EXPECT_NEAR(std::acos(-axis.z()) * 180.0 / 3.14159265358979, 20.0, 0.01) << i;
    leans.push_back(Eigen::Vector3d(axis.x(), axis.y(), 0).normalized());
    sum += axis;
  }
  // ... leaning each way once (eight directions 45 degrees apart), so that the mean is -up.
  for (std::size_t i = 0; i < leans.size(); ++i)
    for (std::size_t j = i + 1; j < leans.size(); ++j)
      EXPECT_LT(leans[i].dot(leans[j]), std::cos(44.0 * 3.14159265358979 / 180.0)) << i << " " << j;
  EXPECT_LT((sum.normalized() + Eigen::Vector3d::UnitZ()).norm(), 1e-5);  // the script's digits
  // No tilt: one orientation, the program's own.
  o.tilt_deg = 0;
  const auto flat = make_robot_tour(o, Eigen::Vector3d(0, 0, 180), 1.5);
  for (const auto& m : urscript::movel_targets(urscript::parse_program(flat.urscript)))
    EXPECT_LT((m.target.rotvec_rad - urscript::tool_rotvec_pointing_down(o.up_robot)).norm(), 1e-6);
  EXPECT_NE(flat.tour_hash, tour.tour_hash);
  o.tilt_deg = 31;
  EXPECT_THROW(make_robot_tour(o, Eigen::Vector3d(0, 0, 180), 1.5), core::InvalidArgument);
}

TEST(RobotTour, HashChangesWithTheTourAndNotOtherwise) {
  RobotTourOptions o;
  const auto a = make_robot_tour(o, Eigen::Vector3d(0, 0, 180), 1.5);
  EXPECT_EQ(a.tour_hash, make_robot_tour(o, Eigen::Vector3d(0, 0, 180), 1.5).tour_hash);
  EXPECT_NE(a.tour_hash, make_robot_tour(o, Eigen::Vector3d(0, 0, 181), 1.5).tour_hash);
  o.dwell_s = 4.0;
  EXPECT_NE(a.tour_hash, make_robot_tour(o, Eigen::Vector3d(0, 0, 180), 1.5).tour_hash);
}

TEST(RobotTour, RefusesARegionTooSmallOrTooFewStationsWithTheReason) {
  RobotTourOptions o;
  o.stations = 5;
  try {
    make_robot_tour(o, Eigen::Vector3d(0, 0, 180), 1.5);
    FAIL() << "5 stations accepted";
  } catch (const core::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("6-12"), std::string::npos) << e.what();
  }
  o.stations = 6;
  o.half_extent_mm = Eigen::Vector3d(5, 50, 50);
  EXPECT_THROW(make_robot_tour(o, Eigen::Vector3d(0, 0, 180), 1.5), core::InvalidArgument);
  o.half_extent_mm = Eigen::Vector3d(50, 50, 50);
  o.dwell_s = 0.1;
  EXPECT_THROW(make_robot_tour(o, Eigen::Vector3d(0, 0, 180), 1.5), core::InvalidArgument);
}

}  // namespace
}  // namespace lamina::planner
