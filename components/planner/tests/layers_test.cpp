// Eq. 10 and Algorithm 2 on hand-computed cases.
#include <gtest/gtest.h>

#include "lamina/core/errors.hpp"
#include "lamina/planner/layers.hpp"
#include "test_grids.hpp"

using namespace lamina::planner;
using lamina::planner::test::flat_grid;
using lamina::planner::test::make_grid;

TEST(LayerCount, Eq10ByHand) {
  EXPECT_EQ(layer_count(4.0, 1.0, 0.5), 7u);  // ceil(3 / 0.5) + 1
  EXPECT_EQ(layer_count(4.2, 1.0, 0.5), 8u);  // ceil(6.4) + 1
  EXPECT_EQ(layer_count(1.3, 1.0, 0.5), 2u);  // ceil(0.6) + 1
  EXPECT_EQ(layer_count(6.0, 1.0, 1.0), 6u);  // exactly 5 steps
  EXPECT_THROW(layer_count(1.0, 1.0, 0.5),
               lamina::core::InvalidArgument);  // nothing above the margin
  EXPECT_THROW(layer_count(3.0, 1.0, 0.0), lamina::core::InvalidArgument);
}

TEST(Layers, FlatGridByHand) {
  // US z = 5, LS z = 1, M = 1, d = 1: D = 4, n_c = ceil(3) + 1 = 4, delta = (5 - 2) / 3 = 1.
  const auto g = flat_grid(2, 3, 2.0, 5.0, 1.0);
  LayerOptions o;
  o.margin_mm = 1.0;
  o.layer_thickness_mm = 1.0;
  o.burr_radius_mm = 1.5;
  o.floor_allowance_mm = 0.0;  // the paper's layers exactly on NLS
  const FloorModel floor(g, o.margin_mm);
  const auto p = interpolate_layers(g, floor, o);
  EXPECT_EQ(p.layer_count, 4u);
  EXPECT_DOUBLE_EQ(p.max_pair_distance_mm, 4.0);
  EXPECT_EQ(p.cut_pairs, 6u);
  // 4 layers x 6 cells, plus the approach from above and the departure upwards.
  ASSERT_EQ(p.waypoints.size(), 26u);
  EXPECT_EQ(p.waypoints.front().kind, WaypointKind::Retract);
  EXPECT_EQ(p.waypoints.back().kind, WaypointKind::Retract);
  EXPECT_NEAR(p.waypoints.front().tip_image_mm.z(), 5.0 + o.retract_clearance_mm, 1e-12);
  EXPECT_NEAR((p.waypoints.front().tip_image_mm - p.waypoints[1].tip_image_mm).head<2>().norm(),
              0.0, 1e-12);
  // Layer 0 serpentine: row 0 over columns 0, 1, 2, then row 1 back over 2, 1, 0.
  const std::uint32_t even[6] = {0, 1, 2, 5, 4, 3};
  for (int k = 0; k < 4; ++k) {
    for (int n = 0; n < 6; ++n) {
      const auto& w = p.waypoints[static_cast<std::size_t>(1 + k * 6 + n)];
      const std::uint32_t expected_cell = (k % 2 == 0) ? even[n] : even[5 - n];
      EXPECT_EQ(w.cell, expected_cell) << "layer " << k << " step " << n;
      EXPECT_EQ(w.layer, static_cast<std::uint32_t>(k));
      EXPECT_NEAR(w.tip_image_mm.z(), 5.0 - k, 1e-12);
      EXPECT_NEAR(w.cut_depth_mm, 1.0, 1e-12);
      EXPECT_NEAR(w.floor_clearance_mm, 3.0 - k, 1e-9);
    }
  }
  // Layer k ends where layer k + 1 starts (same cell): the switch is a step straight down.
  EXPECT_EQ(p.waypoints[6].cell, p.waypoints[7].cell);
  EXPECT_NEAR((p.waypoints[7].tip_image_mm - p.waypoints[6].tip_image_mm).norm(), 1.0, 1e-12);
}

TEST(Layers, PerPairStepFollowsItsOwnThickness) {
  // Thickness grows along x: 3, 4, 5 mm; M = 1, d = 1 -> D = 5, n_c = 5; steps 2/4, 3/4, 4/4.
  const auto g = make_grid(
      2, 3, 2.0, [](double x, double) { return 3.0 + x / 2.0; },
      [](double, double) { return 0.0; });
  LayerOptions o;
  o.margin_mm = 1.0;
  o.layer_thickness_mm = 1.0;
  o.burr_radius_mm = 1.0;
  o.floor_allowance_mm = 0.0;  // the paper's layers exactly on NLS
  const FloorModel floor(g, o.margin_mm);
  const auto p = interpolate_layers(g, floor, o);
  EXPECT_EQ(p.layer_count, 5u);
  EXPECT_NEAR(p.layer_step_mm[0], 0.5, 1e-12);
  EXPECT_NEAR(p.layer_step_mm[1], 0.75, 1e-12);
  EXPECT_NEAR(p.layer_step_mm[2], 1.0, 1e-12);
  // The last layer lies on NLS at every pair.
  for (const auto& w : p.waypoints) {
    if (w.layer == 4 && w.kind == WaypointKind::Cut) {
      EXPECT_NEAR(w.floor_clearance_mm, 0.0, 1e-9);
    }
    EXPECT_GE(w.floor_clearance_mm, -1e-9);
  }
}

TEST(Layers, ThinPairsAreLeftUncutAndMissesAreRetractedAround) {
  auto g = flat_grid(2, 4, 2.0, 5.0, 1.0);
  g.cells[1].upper_image_mm.z() = 1.8;  // 0.8 mm thick, under the 1 mm margin: not cut
  g.cells[6].upper_hit = false;         // row 1, col 2: the ray missed
  LayerOptions o;
  o.margin_mm = 1.0;
  o.layer_thickness_mm = 1.0;
  o.burr_radius_mm = 1.5;
  o.retract_clearance_mm = 3.0;
  o.floor_allowance_mm = 0.0;  // the paper's layers exactly on NLS
  const FloorModel floor(g, o.margin_mm);
  const auto p = interpolate_layers(g, floor, o);
  EXPECT_EQ(p.thin_pairs, 1u);
  EXPECT_EQ(p.missing_pairs, 1u);
  EXPECT_EQ(p.cut_pairs, 6u);
  int retracts = 0;
  for (std::size_t i = 0; i < p.waypoints.size(); ++i) {
    const auto& w = p.waypoints[i];
    EXPECT_NE(w.cell, 6u) << "a missed cell has no waypoint";
    if (w.cell == 1) {
      EXPECT_EQ(w.kind, WaypointKind::Transit);
      EXPECT_NEAR(w.tip_image_mm.z(), 2.0,
                  1e-12);  // on its floor NLS = 1 + 1, above the 1.8 mm bone top
    }
    if (w.kind == WaypointKind::Retract) {
      ++retracts;
      EXPECT_NEAR(w.tip_image_mm.z(), 5.0 + 3.0, 1e-12);  // highest US + retract clearance
    }
  }
  // Row 1 runs 7 -> (6 missing) -> 5: one lift and one descent per layer; plus the approach
  // and the departure.
  EXPECT_EQ(retracts, static_cast<int>(2 * p.layer_count + 2));
}

TEST(Layers, NothingToCutIsRefused) {
  const auto g = flat_grid(2, 2, 2.0, 1.5, 1.0);
  LayerOptions o;
  const FloorModel floor(g, o.margin_mm);
  EXPECT_THROW(interpolate_layers(g, floor, o), lamina::core::InvalidArgument);
}

TEST(Layers, LayerThickerThanTheBurrIsRefused) {
  LayerOptions o;
  o.burr_radius_mm = 1.0;
  o.layer_thickness_mm = 1.2;
  EXPECT_THROW(o.validate(), lamina::core::InvalidArgument);
  o.layer_thickness_mm = 1.0;
  EXPECT_NO_THROW(o.validate());
}

TEST(Blends, ZeroAtTheEndsNeverOverlappingAndAboveTheFloor) {
  const auto g = make_grid(
      3, 5, 2.0, [](double x, double y) { return 5.0 + 0.2 * x - 0.1 * y; },
      [](double x, double) { return 0.5 + 0.1 * x; });
  LayerOptions o;
  o.margin_mm = 1.0;
  o.layer_thickness_mm = 0.5;
  o.burr_radius_mm = 1.5;
  o.blend_max_mm = 0.5;
  const FloorModel floor(g, o.margin_mm);
  auto p = interpolate_layers(g, floor, o);
  assign_blend_radii(p.waypoints, floor, o);
  const auto& w = p.waypoints;
  EXPECT_EQ(w.front().blend_radius_mm, 0.0);
  EXPECT_EQ(w.back().blend_radius_mm, 0.0);
  int blended = 0;
  for (std::size_t i = 1; i + 1 < w.size(); ++i) {
    const double prev = (w[i].tip_image_mm - w[i - 1].tip_image_mm).norm();
    const double next = (w[i + 1].tip_image_mm - w[i].tip_image_mm).norm();
    EXPECT_LE(w[i].blend_radius_mm, 0.45 * std::min(prev, next) + 1e-12);
    EXPECT_LE(w[i].blend_radius_mm, 0.5);
    EXPECT_LE(w[i].blend_radius_mm + w[i + 1].blend_radius_mm, next + 1e-12);
    EXPECT_GE(blend_curve_clearance_mm(w[i - 1].tip_image_mm, w[i].tip_image_mm,
                                       w[i + 1].tip_image_mm, w[i].blend_radius_mm, floor),
              -kFloorTolerance_mm);
    if (w[i].blend_radius_mm > 0) ++blended;
  }
  EXPECT_GT(blended, static_cast<int>(w.size() / 2));
}

TEST(Blends, APeakBetweenADeepCutAndAThinPairIsNotBlendedBelowTheFloor) {
  // A thin pair (high floor) between deep ones: the path climbs to its transit point and goes
  // down again; a blend at that peak would cut under the floor there.
  auto g = flat_grid(1 + 1, 3, 1.0, 6.0, 0.0);
  g.cells[1].lower_image_mm.z() = 5.5;  // NLS at 6.5, above US 6.0: a transit at z = 6.5
  g.cells[4].lower_image_mm.z() = 5.5;
  LayerOptions o;
  o.margin_mm = 1.0;
  o.layer_thickness_mm = 1.0;
  o.burr_radius_mm = 1.0;
  o.blend_max_mm = 0.5;
  const FloorModel floor(g, o.margin_mm);
  auto p = interpolate_layers(g, floor, o);
  assign_blend_radii(p.waypoints, floor, o);
  const auto& w = p.waypoints;
  for (std::size_t i = 1; i + 1 < w.size(); ++i) {
    EXPECT_GE(blend_curve_clearance_mm(w[i - 1].tip_image_mm, w[i].tip_image_mm,
                                       w[i + 1].tip_image_mm, w[i].blend_radius_mm, floor),
              -kFloorTolerance_mm)
        << "waypoint " << i;
  }
}

TEST(Scallop, HeightAndDensification) {
  EXPECT_NEAR(scallop_height_mm(1.5, 2.0), 1.5 - std::sqrt(2.25 - 1.0), 1e-12);
  EXPECT_DOUBLE_EQ(scallop_height_mm(1.0, 3.0), 1.0);
  const double w = stepover_for_scallop_mm(1.5, 0.1);
  EXPECT_NEAR(scallop_height_mm(1.5, w), 0.1, 1e-12);
  const auto g = make_grid(
      3, 2, 3.0, [](double, double y) { return 5.0 + y; }, [](double, double) { return 0.0; });
  const auto d = densify_rows(g, 3);
  EXPECT_EQ(d.rows, 7u);
  EXPECT_NEAR(d.at(1, 0).upper_image_mm.y(), 1.0, 1e-12);
  EXPECT_NEAR(d.at(1, 0).upper_image_mm.z(), 6.0, 1e-12);
  EXPECT_NEAR(d.at(3, 1).upper_image_mm.z(), 8.0, 1e-12);  // an original row is kept as it was
  // The floor of the densified grid is the floor of the original one.
  const FloorModel a(g, 1.0), b(d, 1.0);
  for (double y = 0; y <= 6.0; y += 0.37) {
    EXPECT_NEAR(a.floor_height_mm({1.3, y, 0}), b.floor_height_mm({1.3, y, 0}), 1e-9);
  }
}

TEST(Floor, UnknownNeighboursCountAsHigh) {
  auto g = flat_grid(3, 3, 2.0, 5.0, 1.0);
  g.cells[4].lower_hit = false;         // the centre is unknown
  g.cells[2].lower_image_mm.z() = 2.0;  // one neighbour has a higher floor (3.0)
  const FloorModel f(g, 1.0);
  EXPECT_NEAR(f.floor_height_mm({0, 0, 0}), 2.0, 1e-9);  // a known corner
  EXPECT_NEAR(f.floor_height_mm({3.0, 1.0, 0}), 3.0,
              1e-9);  // next to the unknown centre: the highest
}

TEST(Layers, TheLastLayerKeepsTheTrackingAllowanceAboveTheFloor) {
  const auto g = flat_grid(2, 3, 2.0, 5.0, 1.0);
  LayerOptions o;
  o.margin_mm = 1.0;
  o.layer_thickness_mm = 1.0;
  o.burr_radius_mm = 1.5;
  o.floor_allowance_mm = 0.05;
  const FloorModel floor(g, o.margin_mm);
  const auto p = interpolate_layers(g, floor, o);
  EXPECT_EQ(p.layer_count, 4u);  // Eq. 10 on D and M, unchanged
  for (const auto& w : p.waypoints) {
    if (w.kind == WaypointKind::Cut && w.layer == 3) {
      EXPECT_NEAR(w.floor_clearance_mm, 0.05, 1e-9);
    }
    EXPECT_GE(w.floor_clearance_mm, 0.05 - 1e-9);
  }
  o.floor_allowance_mm = 1.5;  // more than a layer
  EXPECT_THROW(o.validate(), lamina::core::InvalidArgument);
}
