// Algorithm 1 per stage on a 40 mm cube ROI at 0.3 mm (about 134^3 voxels) cut from a
// 512 x 512 x 300 phantom (noise 20 HU: a noise-free volume would flatter ITK's data-dependent
// median, see baseline-roi.md), with itk::MedianImageFilter on the same ROI in the same run,
// and the whole volume as one box. Prints Google Benchmark's table, then a summary with the
// ratios to ITK measured here.
#include <benchmark/benchmark.h>

#include <cstdio>
#include <map>
#include <memory>
#include <string>
#include <thread>

#include "itk_median.hpp"
#include "lamina/imaging/phantom.hpp"
#include "lamina/roi/isosurface.hpp"
#include "lamina/roi/roi.hpp"

namespace {

using lamina::imaging::BoundingBox;
using lamina::imaging::Volume;

struct Fixture {
  std::unique_ptr<lamina::imaging::PhantomModel> model;
  std::unique_ptr<Volume> full;
  BoundingBox roi_box;    // 39.6 mm cube on the lamina: 132 voxel centres + the median margin = 134
  BoundingBox whole_box;  // every voxel of the volume
  std::unique_ptr<lamina::roi::CroppedRoi> filled;
  std::unique_ptr<Volume> filtered;
};

Fixture& fixture() {
  static Fixture f = [] {
    Fixture x;
    lamina::imaging::PhantomOptions o;
    o.spacing_mm = Eigen::Vector3d::Constant(0.3);
    o.fov_mm = Eigen::Vector3d(512 * 0.3, 512 * 0.3, 300 * 0.3);
    std::fprintf(stderr, "generating the 512 x 512 x 300 phantom...\n");
    x.model = std::make_unique<lamina::imaging::PhantomModel>(o);
    x.full = std::make_unique<Volume>(lamina::imaging::generate_phantom(*x.model));
    const BoundingBox lamina_box = x.model->default_box();
    x.roi_box.box_id = "cube40";
    x.roi_box.bounds_mm = {-19.8, 19.8, -19.8, 19.8, -19.8, 19.8};
    x.roi_box.T_image_box = lamina_box.T_image_box;
    Eigen::Vector3d centre = Eigen::Vector3d::Zero();
    for (const auto& c : lamina_box.corners_image_mm()) centre += c / 8.0;
    // Centre on a voxel centre so that the cube holds exactly 133 centres per axis.
    centre = x.full->index_to_physical(x.full->physical_to_index(centre).array().round().matrix());
    x.roi_box.T_image_box.block<3, 1>(0, 3) = centre;
    const auto e = x.full->physical_bounds_of_voxel_edges();
    x.whole_box.box_id = "whole";
    x.whole_box.bounds_mm = {e.min_mm.x(), e.max_mm.x(), e.min_mm.y(),
                             e.max_mm.y(), e.min_mm.z(), e.max_mm.z()};
    x.filled =
        std::make_unique<lamina::roi::CroppedRoi>(lamina::roi::crop_and_fill(*x.full, x.roi_box));
    x.filtered = std::make_unique<Volume>(lamina::roi::median3x3x3(x.filled->volume));
    const auto& d = x.filled->volume.dims();
    std::fprintf(stderr, "ROI %u x %u x %u = %.2f M voxels; median path %s; %u hardware threads\n",
                 d[0], d[1], d[2], x.filled->volume.voxel_count() / 1e6,
                 lamina::roi::to_string(lamina::roi::best_median_isa()),
                 std::thread::hardware_concurrency());
    return x;
  }();
  return f;
}

std::map<std::string, double>& mean_ms() {
  static std::map<std::string, double> m;
  return m;
}

// Mean wall time per iteration, kept for the summary (the last repetition wins).
class Timer {
 public:
  Timer(benchmark::State& state, std::string name) : state_(state), name_(std::move(name)) {}
  ~Timer() {
    if (state_.iterations() > 0) mean_ms()[name_] = total_ms_ / double(state_.iterations());
  }
  void add(double ms) { total_ms_ += ms; }

 private:
  benchmark::State& state_;
  std::string name_;
  double total_ms_ = 0;
};

double elapsed_ms(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

void BM_RoiCropFill(benchmark::State& state) {
  auto& f = fixture();
  Timer timer(state, "roi crop+fill");
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    auto crop = lamina::roi::crop_and_fill(*f.full, f.roi_box);
    benchmark::DoNotOptimize(crop.volume.data());
    timer.add(elapsed_ms(t0));
  }
  state.counters["voxels"] = double(f.filled->volume.voxel_count());
}

// As an edit after other work sees it: the source volume is not in cache (a 64 MiB sweep,
// outside the timed region, evicts it first).
void BM_RoiCropFillCold(benchmark::State& state) {
  auto& f = fixture();
  Timer timer(state, "roi crop+fill (cold cache)");
  std::vector<char> sweep(64 << 20, 1);
  for (auto _ : state) {
    state.PauseTiming();
    for (std::size_t i = 0; i < sweep.size(); i += 64) sweep[i] = static_cast<char>(sweep[i] + 1);
    benchmark::ClobberMemory();
    state.ResumeTiming();
    const auto t0 = std::chrono::steady_clock::now();
    auto crop = lamina::roi::crop_and_fill(*f.full, f.roi_box);
    benchmark::DoNotOptimize(crop.volume.data());
    timer.add(elapsed_ms(t0));
  }
}

void BM_RoiMedian(benchmark::State& state) {
  auto& f = fixture();
  lamina::roi::MedianOptions o;
  o.auto_isa = state.range(0) < 0;
  o.isa = static_cast<lamina::roi::MedianIsa>(std::max<int64_t>(0, state.range(0)));
  o.threads = static_cast<unsigned>(state.range(1));
  const std::string isa =
      lamina::roi::to_string(lamina::roi::median_isa_for(f.filled->volume.dims(), o));
  state.SetLabel(isa + ", " + std::to_string(o.threads) + " threads");
  Timer timer(state, "roi median " + isa + " x" + std::to_string(o.threads));
  Volume out = f.filled->volume;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    lamina::roi::median3x3x3(f.filled->volume.data(), f.filled->volume.dims(), out.data(), o);
    benchmark::ClobberMemory();
    timer.add(elapsed_ms(t0));
  }
  state.counters["ns_per_voxel"] = benchmark::Counter(
      double(f.filled->volume.voxel_count()),
      benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void BM_RoiItkMedian(benchmark::State& state) {
  auto& f = fixture();
  Timer timer(state, "roi median ITK");
  Volume out = f.filled->volume;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    lamina::roi::reference::itk_median3x3x3(f.filled->volume.data(), f.filled->volume.dims(),
                                            out.data());
    benchmark::ClobberMemory();
    timer.add(elapsed_ms(t0));
  }
  // Checked here too, so the ratio compares equal outputs.
  state.counters["equal_to_lamina"] =
      std::equal(out.data(), out.data() + out.voxel_count(), f.filtered->data()) ? 1.0 : 0.0;
}

void BM_RoiIsosurface(benchmark::State& state) {
  auto& f = fixture();
  Timer timer(state, "roi isosurface");
  std::size_t triangles = 0;
  const double iso = lamina::roi::RoiOptions{}.isovalue();
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto mesh = lamina::roi::isosurface(*f.filtered, iso);
    triangles = mesh.triangle_count();
    timer.add(elapsed_ms(t0));
  }
  state.counters["triangles"] = double(triangles);
}

void run_total(benchmark::State& state, const BoundingBox& box, const std::string& name) {
  auto& f = fixture();
  Timer total(state, name + " total");
  double crop = 0, median = 0, iso = 0;
  std::size_t triangles = 0, voxels = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = lamina::roi::extract_roi(*f.full, box);
    total.add(elapsed_ms(t0));
    crop += r.timings.crop_fill_ms;
    median += r.timings.median_ms;
    iso += r.timings.isosurface_ms;
    triangles = r.mesh.triangle_count();
    voxels = r.filtered.voxel_count();
  }
  const double n = double(state.iterations());
  state.counters["crop_fill_ms"] = crop / n;
  state.counters["median_ms"] = median / n;
  state.counters["isosurface_ms"] = iso / n;
  state.counters["triangles"] = double(triangles);
  state.counters["voxels"] = double(voxels);
  mean_ms()[name + " crop+fill (in total)"] = crop / n;
  mean_ms()[name + " median (in total)"] = median / n;
  mean_ms()[name + " isosurface (in total)"] = iso / n;
}

void BM_RoiTotal(benchmark::State& state) { run_total(state, fixture().roi_box, "roi"); }
void BM_WholeVolumeTotal(benchmark::State& state) {
  run_total(state, fixture().whole_box, "whole volume");
}

void BM_WholeVolumeItkMedian(benchmark::State& state) {
  auto& f = fixture();
  Timer timer(state, "whole volume median ITK");
  Volume out = *f.full;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    lamina::roi::reference::itk_median3x3x3(f.full->data(), f.full->dims(), out.data());
    benchmark::ClobberMemory();
    timer.add(elapsed_ms(t0));
  }
}

void register_all() {
  using benchmark::kMillisecond;
  benchmark::RegisterBenchmark("roi/crop_fill", BM_RoiCropFill)->Unit(kMillisecond)->MinTime(1.0);
  benchmark::RegisterBenchmark("roi/crop_fill_cold", BM_RoiCropFillCold)
      ->Unit(kMillisecond)
      ->Iterations(50);
  auto* median =
      benchmark::RegisterBenchmark("roi/median", BM_RoiMedian)->Unit(kMillisecond)->MinTime(1.0);
  median->ArgNames({"isa", "threads"});
  median->Args({-1, 2})->Args({-1, 1});
  for (const auto isa : lamina::roi::supported_median_isas()) {
    if (isa != lamina::roi::MedianIsa::kScalar) median->Args({static_cast<int64_t>(isa), 2});
  }
  median->Args({static_cast<int64_t>(lamina::roi::MedianIsa::kScalar), 2});
  benchmark::RegisterBenchmark("roi/median_itk", BM_RoiItkMedian)
      ->Unit(kMillisecond)
      ->Iterations(5);
  benchmark::RegisterBenchmark("roi/isosurface", BM_RoiIsosurface)
      ->Unit(kMillisecond)
      ->MinTime(1.0);
  benchmark::RegisterBenchmark("roi/total", BM_RoiTotal)->Unit(kMillisecond)->MinTime(2.0);
  benchmark::RegisterBenchmark("whole_volume/total", BM_WholeVolumeTotal)
      ->Unit(kMillisecond)
      ->Iterations(3);
  benchmark::RegisterBenchmark("whole_volume/median_itk", BM_WholeVolumeItkMedian)
      ->Unit(kMillisecond)
      ->Iterations(1);
}

}  // namespace

int main(int argc, char** argv) {
  register_all();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  fixture();  // build the phantom before any timing
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  auto& m = mean_ms();
  std::printf("\nsummary (mean wall ms per run)\n");
  for (const auto& [name, ms] : m) std::printf("  %-40s %10.2f\n", name.c_str(), ms);
  const auto ratio = [&](const std::string& a, const std::string& b) {
    if (m.count(a) && m.count(b) && m[b] > 0)
      std::printf("  %-60s %8.1fx\n", (a + " / " + b).c_str(), m[a] / m[b]);
  };
  const std::string best =
      std::string("roi median ") + lamina::roi::to_string(lamina::roi::best_median_isa()) + " x2";
  std::printf("ratios (same run)\n");
  ratio("roi median ITK", best);
  ratio("whole volume median ITK", "whole volume median (in total)");
  if (m.count("roi total"))
    std::printf("  roi total %.2f ms against the 50 ms budget\n", m["roi total"]);
  return 0;
}
