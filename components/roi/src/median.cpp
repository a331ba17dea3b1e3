// Runtime dispatch and threading of the 3x3x3 median; the kernel itself is median_kernel.inc,
// compiled here once per instruction set. Only this file carries ISA-specific code, and only
// inside `#pragma GCC target` regions, so the rest of the binary stays plain x86-64.
#include "lamina/roi/median.hpp"

#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include "lamina/core/errors.hpp"
#include "median_network.inc"

namespace lamina::roi {
namespace {

namespace scalar {
#define LAMINA_MEDIAN_V std::int16_t
#define LAMINA_MEDIAN_LANES 1
#include "median_kernel.inc"
#undef LAMINA_MEDIAN_V
#undef LAMINA_MEDIAN_LANES
}  // namespace scalar

// SSE2 is part of x86-64 itself: no target attribute needed.
namespace sse2 {
typedef std::int16_t v8i16 __attribute__((vector_size(16)));
#define LAMINA_MEDIAN_V v8i16
#define LAMINA_MEDIAN_LANES 8
#include "median_kernel.inc"
#undef LAMINA_MEDIAN_V
#undef LAMINA_MEDIAN_LANES
}  // namespace sse2

#pragma GCC push_options
#pragma GCC target("avx2")
namespace avx2 {
typedef std::int16_t v16i16 __attribute__((vector_size(32)));
#define LAMINA_MEDIAN_V v16i16
#define LAMINA_MEDIAN_LANES 16
#include "median_kernel.inc"
#undef LAMINA_MEDIAN_V
#undef LAMINA_MEDIAN_LANES
}  // namespace avx2
#pragma GCC pop_options

#pragma GCC push_options
#pragma GCC target("avx512f,avx512bw")
namespace avx512 {
typedef std::int16_t v32i16 __attribute__((vector_size(64)));
#define LAMINA_MEDIAN_V v32i16
#define LAMINA_MEDIAN_LANES 32
#include "median_kernel.inc"
#undef LAMINA_MEDIAN_V
#undef LAMINA_MEDIAN_LANES
}  // namespace avx512
#pragma GCC pop_options

using RowKernel = void (*)(const std::int16_t*, std::uint32_t, std::uint32_t, std::uint32_t,
                           std::int16_t*, std::size_t, std::size_t, std::int16_t*);

struct KernelChoice {
  RowKernel kernel;
  std::uint32_t lanes;
};

KernelChoice kernel_for(MedianIsa isa) {
  switch (isa) {
    case MedianIsa::kAvx512:
      return {avx512::median_rows, avx512::kLanes};
    case MedianIsa::kAvx2:
      return {avx2::median_rows, avx2::kLanes};
    case MedianIsa::kSse2:
      return {sse2::median_rows, sse2::kLanes};
    case MedianIsa::kScalar:
      break;
  }
  return {scalar::median_rows, scalar::kLanes};
}

bool cpu_has(MedianIsa isa) {
  switch (isa) {
    case MedianIsa::kAvx512:
      return __builtin_cpu_supports("avx512f") && __builtin_cpu_supports("avx512bw");
    case MedianIsa::kAvx2:
      return __builtin_cpu_supports("avx2");
    case MedianIsa::kSse2:
      return __builtin_cpu_supports("sse2");
    case MedianIsa::kScalar:
      return true;
  }
  return false;
}

// The widest path, no wider than `isa`, whose vectors fit in one row of nx voxels.
MedianIsa narrow_to_fit(MedianIsa isa, std::uint32_t nx) {
  for (MedianIsa candidate : {MedianIsa::kAvx512, MedianIsa::kAvx2, MedianIsa::kSse2}) {
    if (static_cast<int>(candidate) <= static_cast<int>(isa) && kernel_for(candidate).lanes <= nx)
      return candidate;
  }
  return MedianIsa::kScalar;
}

}  // namespace

const char* to_string(MedianIsa isa) {
  switch (isa) {
    case MedianIsa::kScalar:
      return "scalar";
    case MedianIsa::kSse2:
      return "sse2";
    case MedianIsa::kAvx2:
      return "avx2";
    case MedianIsa::kAvx512:
      return "avx512bw";
  }
  return "unknown";
}

std::vector<MedianIsa> supported_median_isas() {
  std::vector<MedianIsa> out;
  for (MedianIsa isa :
       {MedianIsa::kAvx512, MedianIsa::kAvx2, MedianIsa::kSse2, MedianIsa::kScalar}) {
    if (cpu_has(isa)) out.push_back(isa);
  }
  return out;
}

MedianIsa best_median_isa() { return supported_median_isas().front(); }

MedianIsa median_isa_for(const imaging::Dims& dims, const MedianOptions& options) {
  if (!options.auto_isa && !cpu_has(options.isa)) {
    throw core::InvalidArgument(std::string("median3x3x3: this CPU does not support ") +
                                to_string(options.isa));
  }
  return narrow_to_fit(options.auto_isa ? best_median_isa() : options.isa, dims[0]);
}

void median3x3x3(const std::int16_t* in, const imaging::Dims& dims, std::int16_t* out,
                 const MedianOptions& options) {
  const std::uint32_t nx = dims[0], ny = dims[1], nz = dims[2];
  if (nx == 0 || ny == 0 || nz == 0) {
    throw core::InvalidArgument("median3x3x3: dims must be positive, got " + std::to_string(nx) +
                                " x " + std::to_string(ny) + " x " + std::to_string(nz));
  }
  const std::size_t bytes = std::size_t{nx} * ny * nz * sizeof(std::int16_t);
  const auto* in_bytes = reinterpret_cast<const char*>(in);
  const auto* out_bytes = reinterpret_cast<const char*>(out);
  if (in_bytes < out_bytes + bytes && out_bytes < in_bytes + bytes) {
    throw core::InvalidArgument("median3x3x3: input and output buffers overlap");
  }
  const KernelChoice choice = kernel_for(median_isa_for(dims, options));

  const std::size_t rows = std::size_t{ny} * nz;
  unsigned threads =
      options.threads ? options.threads : std::max(1u, std::thread::hardware_concurrency());
  // A thread costs ~50 us to start; below ~64 rows per thread it is not worth it.
  threads = static_cast<unsigned>(std::clamp<std::size_t>(rows / 64, 1, threads));
  const std::size_t scratch_per_thread = 9 * (std::size_t{nx} + 2);
  std::vector<std::int16_t> scratch(scratch_per_thread * threads);
  auto run = [&](unsigned t) {
    const std::size_t begin = rows * t / threads, end = rows * (t + 1) / threads;
    choice.kernel(in, nx, ny, nz, out, begin, end, scratch.data() + scratch_per_thread * t);
  };
  std::vector<std::thread> workers;
  workers.reserve(threads - 1);
  for (unsigned t = 1; t < threads; ++t) workers.emplace_back(run, t);
  run(0);
  for (auto& w : workers) w.join();
}

imaging::Volume median3x3x3(const imaging::Volume& in, const MedianOptions& options) {
  imaging::Volume out(in.dims(), in.spacing_mm(), in.origin_mm(), in.direction(),
                      imaging::allocate_voxels(in.voxel_count()));
  median3x3x3(in.data(), in.dims(), out.data(), options);
  return out;
}

}  // namespace lamina::roi
