// The 3 x 3 x 3 median filter (radius 1) on int16 volumes, the one stage of Algorithm 1 where
// the library (itk::MedianImageFilter, ~390 ms on a 134^3 ROI with 2 threads) cannot meet the
// interactive budget (baseline-roi.md). Hand-written, equal voxel for voxel to ITK's filter:
//   - median of the 27 neighbours (rank 13 of 27, unambiguous for an odd count);
//   - border: ITK's ZeroFluxNeumann condition, i.e. an index outside the volume is clamped to
//     the nearest edge voxel, independently per axis.
// Method: for each x, the 9 values of the (y, z) neighbourhood are sorted once with a 25-
// comparator network and reused by the three outputs x-1, x, x+1; the median of three sorted
// columns is then a pruned 55-comparator merge network (tools/gen_median_network.py). Both
// networks are branch-free min/max sequences, vectorised across consecutive x (32 lanes with
// AVX-512BW, 16 with AVX2, 8 with SSE2) and chosen at run time, so the binary runs on any
// x86-64; rows are shared out to threads.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "lamina/imaging/volume.hpp"

namespace lamina::roi {

enum class MedianIsa { kScalar, kSse2, kAvx2, kAvx512 };
const char* to_string(MedianIsa isa);

// What this CPU can run, best first (kScalar is always last and always present).
std::vector<MedianIsa> supported_median_isas();
MedianIsa best_median_isa();

struct MedianOptions {
  // Worker threads (the calling thread is one of them); 0 = std::thread::hardware_concurrency().
  unsigned threads = 0;
  // Instruction set: best_median_isa() when auto_isa, else `isa` (one the CPU lacks is an
  // core::InvalidArgument; tests force each path to compare it with ITK).
  bool auto_isa = true;
  MedianIsa isa = MedianIsa::kScalar;
};

// out receives nx*ny*nz voxels; in and out must not overlap. A dimension of zero is an error.
// Volumes narrower in x than an instruction set's lane count use the next narrower one.
void median3x3x3(const std::int16_t* in, const imaging::Dims& dims, std::int16_t* out,
                 const MedianOptions& options = {});

// The instruction set median3x3x3 will use for these dims and options (it narrows for small nx).
MedianIsa median_isa_for(const imaging::Dims& dims, const MedianOptions& options);

// Same geometry as `in`, every voxel replaced by the median of its 3x3x3 neighbourhood.
imaging::Volume median3x3x3(const imaging::Volume& in, const MedianOptions& options = {});

}  // namespace lamina::roi
