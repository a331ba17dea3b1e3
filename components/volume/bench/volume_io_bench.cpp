// Load time per format for a 512 x 512 x 300 int16 CT-like volume (the phantom's anatomy in a
// large, noisy field of view, so that compression behaves like real CT rather than zeros).
// The files are written once to a temporary folder before the benchmarks run; write times are
// printed too. Environment: LAMINA_BENCH_DICOM_SLICES overrides the DICOM slice count.
#include "lamina/volume/phantom_files.hpp"
#include "lamina/volume/volume_io.hpp"

#include <benchmark/benchmark.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

namespace fs = std::filesystem;
using lamina::volume::load_volume;

namespace {

fs::path g_dir;

double seconds_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

void BM_Load(benchmark::State& state, const std::string& name) {
  const std::string path = (g_dir / name).string();
  std::size_t voxels = 0;
  for (auto _ : state) {
    const auto v = load_volume(path);
    voxels = v.voxel_count();
    benchmark::DoNotOptimize(v.data());
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * voxels * 2));
  state.counters["voxels"] = static_cast<double>(voxels);
  std::error_code ec;
  if (fs::is_directory(path)) {
    std::uintmax_t total = 0;
    for (const auto& e : fs::directory_iterator(path)) total += e.file_size();
    state.counters["file_MB"] = static_cast<double>(total) / 1e6;
  } else {
    state.counters["file_MB"] = static_cast<double>(fs::file_size(path, ec)) / 1e6;
  }
}

}  // namespace

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  g_dir = fs::temp_directory_path() / ("lamina_volume_bench_" + std::to_string(::getpid()));
  fs::create_directories(g_dir);

  lamina::volume::PhantomOptions o;
  o.spacing_mm = Eigen::Vector3d(0.3, 0.3, 0.3);
  o.fov_mm = Eigen::Vector3d(512 * 0.3, 512 * 0.3, 300 * 0.3);
  auto t0 = std::chrono::steady_clock::now();
  const auto volume = lamina::volume::generate_phantom(o);
  std::printf("volume %u x %u x %u int16 (%.0f MB), phantom generated in %.2f s\n",
              volume.dims()[0], volume.dims()[1], volume.dims()[2], volume.voxel_count() * 2 / 1e6,
              seconds_since(t0));

  for (const std::string name : {"v.nrrd", "v.nii", "v.nii.gz", "v.mha"}) {
    t0 = std::chrono::steady_clock::now();
    lamina::volume::save_volume(volume, (g_dir / name).string());
    std::printf("write %-9s %.2f s\n", name.c_str(), seconds_since(t0));
  }
  // DICOM: one file per slice. All 300 slices are written unless overridden; the benchmark
  // name carries the slice count so a reduced run is never mistaken for the full one.
  std::uint32_t slices = volume.dims()[2];
  if (const char* env = std::getenv("LAMINA_BENCH_DICOM_SLICES")) {
    slices = std::min<std::uint32_t>(slices, static_cast<std::uint32_t>(std::atoi(env)));
  }
  const std::string dicom_name = "dicom_" + std::to_string(slices) + "_slices";
  {
    lamina::imaging::Volume part(
        {volume.dims()[0], volume.dims()[1], slices}, volume.spacing_mm(), volume.origin_mm(),
        volume.direction(),
        lamina::imaging::VoxelBuffer(volume.data(), volume.data() + std::size_t(volume.dims()[0]) *
                                                                        volume.dims()[1] * slices));
    t0 = std::chrono::steady_clock::now();
    lamina::volume::save_dicom_series(part, (g_dir / dicom_name).string());
    std::printf("write %s %.2f s\n", dicom_name.c_str(), seconds_since(t0));
  }
  std::fflush(stdout);

  for (const std::string name : {"v.nrrd", "v.nii", "v.nii.gz", "v.mha"}) {
    benchmark::RegisterBenchmark(("load/" + name.substr(2)).c_str(), BM_Load, name)
        ->Unit(benchmark::kMillisecond)
        ->Iterations(3);
  }
  benchmark::RegisterBenchmark(("load/" + dicom_name).c_str(), BM_Load, dicom_name)
      ->Unit(benchmark::kMillisecond)
      ->Iterations(3);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  fs::remove_all(g_dir);
  return 0;
}
