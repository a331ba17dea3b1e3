// From SurfacePairs to verified URScript (METHOD §5-8; issue budget: N = 48 in at most 5 ms,
// 10,000 points in at most 200 ms), with the virtual force's share, on the phantom. Pairs come
// from the phantom's analytic surfaces over the default box (the sampler has its own bench).
#include <chrono>
#include <cmath>

#include <benchmark/benchmark.h>

#include "lamina/imaging/phantom.hpp"
#include "lamina/planner/plan.hpp"

using namespace lamina;
using namespace lamina::planner;

namespace {

std::int64_t now_ns() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

const imaging::PhantomModel& model() {
  static const imaging::PhantomModel m(imaging::PhantomOptions{});
  return m;
}
const imaging::Volume& volume() {
  static const imaging::Volume v = imaging::generate_phantom(model());
  return v;
}

// A rows x cols grid over the default box, like the sampler's for N = rows * cols.
SurfaceGrid grid(std::uint32_t rows, std::uint32_t cols) {
  const auto box = model().default_box();
  SurfaceGrid g;
  g.rows = rows;
  g.cols = cols;
  g.up_image = model().up_direction_image();
  const auto& b = box.bounds_mm;
  for (std::uint32_t r = 0; r < rows; ++r) {
    for (std::uint32_t c = 0; c < cols; ++c) {
      const double xb = b[0] + 0.6 + (b[1] - b[0] - 1.2) * c / (cols - 1);
      const double yb = b[2] + 0.6 + (b[3] - b[2] - 1.2) * r / (rows - 1);
      const Eigen::Vector3d a =
          model().image_to_anat((box.T_image_box * Eigen::Vector4d(xb, yb, b[5], 1)).head<3>());
      SurfaceCell cell;
      cell.row = r;
      cell.col = c;
      cell.upper_hit = cell.lower_hit = true;
      cell.upper_image_mm =
          model().anat_to_image({a.x(), a.y(), model().upper_surface_z(a.x(), a.y())});
      cell.lower_image_mm =
          model().anat_to_image({a.x(), a.y(), model().lower_surface_z(a.x(), a.y())});
      g.cells.push_back(cell);
    }
  }
  return g;
}

RegistrationInput registration() {
  RegistrationInput r;
  r.registration_id = "bench";
  r.valid = true;
  r.stamp_ns = now_ns();
  r.T_robot_image.topRightCorner<3, 1>() = Eigen::Vector3d(450, 0, 120);
  return r;
}

// Plans on the grid as sampled (scallop 0) so that the point count is the one named; the
// densified plan is benchmarked separately.
void run(benchmark::State& state, std::uint32_t rows, std::uint32_t cols, double scallop_mm,
         VelocityMode mode) {
  const auto g = grid(rows, cols);
  PlanOptions o;
  o.scallop_tolerance_mm = scallop_mm;
  o.velocity.mode = mode;
  const auto reg = registration();
  (void)volume();
  double force_ms = 0, total_ms = 0, interp_ms = 0, blends_ms = 0, verify_ms = 0, script_ms = 0;
  std::size_t waypoints = 0;
  for (auto _ : state) {
    const Plan p = make_plan(g, volume(), reg, o, now_ns());
    if (!p.verified()) state.SkipWithError(p.violations.front().message.c_str());
    force_ms += p.timings.virtual_force_ms;
    total_ms += p.timings.total_ms;
    interp_ms += p.timings.interpolation_ms;
    blends_ms += p.timings.blends_ms;
    verify_ms += p.timings.verify_ms;
    script_ms += p.timings.script_ms;
    waypoints = p.waypoints().size();
    benchmark::DoNotOptimize(p.urscript.data());
  }
  state.counters["points"] = static_cast<double>(rows) * cols;
  state.counters["waypoints"] = static_cast<double>(waypoints);
  state.counters["total_ms"] = total_ms / static_cast<double>(state.iterations());
  state.counters["virtual_force_ms"] = force_ms / static_cast<double>(state.iterations());
  const double n = static_cast<double>(state.iterations());
  state.counters["interpolation_ms"] = interp_ms / n;
  state.counters["blends_ms"] = blends_ms / n;
  state.counters["verify_ms"] = verify_ms / n;
  state.counters["script_ms"] = script_ms / n;
  state.counters["virtual_force_share"] = total_ms > 0 ? force_ms / total_ms : 0.0;
}

void BM_Plan_N48(benchmark::State& s) { run(s, 6, 8, 0.0, VelocityMode::ImageDriven); }
void BM_Plan_N48_Constant(benchmark::State& s) { run(s, 6, 8, 0.0, VelocityMode::Constant); }
void BM_Plan_N48_Densified(benchmark::State& s) { run(s, 6, 8, 0.02, VelocityMode::ImageDriven); }
void BM_Plan_N10000(benchmark::State& s) { run(s, 80, 125, 0.0, VelocityMode::ImageDriven); }
void BM_Plan_N10000_Constant(benchmark::State& s) { run(s, 80, 125, 0.0, VelocityMode::Constant); }

}  // namespace

BENCHMARK(BM_Plan_N48)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Plan_N48_Constant)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Plan_N48_Densified)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Plan_N10000)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK(BM_Plan_N10000_Constant)->Unit(benchmark::kMillisecond)->Iterations(5);
BENCHMARK_MAIN();
