// Sampler timings (issue 5: N = 48 at most 1 ms; 10,000 rays at most 50 ms), on the default
// phantom and its default box. Baseline in the same run: the same rays marched without sub-voxel
// refinement, to show what the refinement costs.
#include <benchmark/benchmark.h>

#include "lamina/imaging/phantom.hpp"
#include "lamina/sampler/sampler.hpp"

namespace {
const lamina::imaging::PhantomModel& model() {
  static const lamina::imaging::PhantomModel m{lamina::imaging::PhantomOptions{}};
  return m;
}
const lamina::imaging::Volume& volume() {
  static const auto v = lamina::imaging::generate_phantom(model());
  return v;
}

void run(benchmark::State& state, std::uint32_t n, double tolerance_mm) {
  lamina::sampler::SamplerOptions o;
  o.max_points = n;
  o.ray.tolerance_mm = tolerance_mm;
  const auto box = model().default_box();
  std::size_t cells = 0, hits = 0;
  for (auto _ : state) {
    const auto s = lamina::sampler::sample_surfaces(volume(), box, o);
    cells = s.cells.size();
    hits = s.hits_upper() + s.hits_lower();
    benchmark::DoNotOptimize(s.cells.data());
  }
  state.counters["lights"] = static_cast<double>(cells);
  state.counters["rays"] = static_cast<double>(2 * cells);
  state.counters["hits"] = static_cast<double>(hits);
}

void BM_Sample_N48(benchmark::State& s) { run(s, 48, 1e-4); }
void BM_Sample_N10000(benchmark::State& s) { run(s, 10000, 1e-4); }
// Baseline: a tolerance as wide as the march step, i.e. no sub-voxel refinement at all.
void BM_Sample_N10000_NoRefinement(benchmark::State& s) { run(s, 10000, 1.0); }
}  // namespace

BENCHMARK(BM_Sample_N48)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Sample_N10000)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_Sample_N10000_NoRefinement)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
