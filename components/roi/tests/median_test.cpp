// The hand-written median equals itk::MedianImageFilter (radius 1, ZeroFluxNeumann border)
// voxel for voxel, on every instruction-set path this CPU has, on odd sizes (including sizes
// narrower than a vector and sizes that leave a partial last vector), full-range noise with
// the int16 extremes, and phantom data.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdint>
#include <random>
#include <string>
#include <vector>

#include "lamina/core/errors.hpp"
#include "itk_median.hpp"
#include "lamina/imaging/phantom.hpp"
#include "lamina/roi/median.hpp"
#include "median_network.inc"

namespace {

using lamina::imaging::Dims;
using lamina::roi::MedianIsa;
using lamina::roi::MedianOptions;

std::vector<std::int16_t> noise(const Dims& d, std::uint32_t seed) {
  std::vector<std::int16_t> v(std::size_t{d[0]} * d[1] * d[2]);
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> value(-32768, 32767);
  std::uniform_int_distribution<int> pick(0, 9);
  for (auto& x : v) {
    // A tenth of the voxels at each extreme: ties and saturated values are where a wrong
    // comparison (unsigned, or a saturating subtract) would show.
    const int p = pick(rng);
    x = static_cast<std::int16_t>(p == 0 ? -32768 : p == 1 ? 32767 : value(rng));
  }
  return v;
}

std::string dims_name(const Dims& d) {
  return std::to_string(d[0]) + "x" + std::to_string(d[1]) + "x" + std::to_string(d[2]);
}

// Index of the first voxel that differs, or -1.
long first_difference(const std::vector<std::int16_t>& a, const std::vector<std::int16_t>& b) {
  const auto m = std::mismatch(a.begin(), a.end(), b.begin());
  return m.first == a.end() ? -1 : static_cast<long>(m.first - a.begin());
}

}  // namespace

TEST(MedianNetwork, SortNineSortsEveryZeroOneInput) {
  // 0-1 principle: a comparator network sorts every input iff it sorts every 0-1 input.
  for (int bits = 0; bits < 512; ++bits) {
    int v[9];
    for (int i = 0; i < 9; ++i) v[i] = (bits >> i) & 1;
#define CE(a, b) \
  if (v[a] > v[b]) std::swap(v[a], v[b]);
    LAMINA_MEDIAN_SORT9(CE)
#undef CE
    ASSERT_TRUE(std::is_sorted(v, v + 9)) << "input bits " << bits;
  }
}

TEST(MedianNetwork, SelectorFindsRankThirteenOfThreeSortedColumns) {
  for (int a = 0; a <= 9; ++a) {
    for (int b = 0; b <= 9; ++b) {
      for (int c = 0; c <= 9; ++c) {
        int w[27];
        const int zeros[3] = {a, b, c};
        for (int col = 0; col < 3; ++col) {
          for (int i = 0; i < 9; ++i) w[9 * col + i] = i < zeros[col] ? 0 : 1;
        }
        const int expected = (a + b + c) > 13 ? 0 : 1;  // rank 13 is 0 iff at least 14 zeros
#define CE_BOTH(x, y) \
  if (w[x] > w[y]) std::swap(w[x], w[y]);
#define CE_MIN(x, y) w[x] = std::min(w[x], w[y]);
#define CE_MAX(x, y) w[y] = std::max(w[x], w[y]);
        LAMINA_MEDIAN_SELECT27(CE_BOTH, CE_MIN, CE_MAX)
#undef CE_BOTH
#undef CE_MIN
#undef CE_MAX
        ASSERT_EQ(w[LAMINA_MEDIAN_SELECT_OUTPUT], expected) << a << " " << b << " " << c;
      }
    }
  }
}

TEST(Median, EqualsItkOnNoiseForEveryPathSizeAndThreadCount) {
  const std::vector<Dims> sizes = {{1, 1, 1},  {2, 1, 1},    {1, 3, 1},  {3, 1, 5},  {7, 5, 3},
                                   {8, 2, 2},  {9, 4, 3},    {15, 3, 2}, {16, 2, 3}, {17, 3, 3},
                                   {31, 2, 2}, {32, 3, 2},   {33, 4, 3}, {47, 5, 6}, {63, 3, 2},
                                   {65, 7, 5}, {37, 23, 11}, {134, 9, 7}};
  std::uint32_t seed = 7;
  for (const Dims& d : sizes) {
    const auto in = noise(d, seed++);
    std::vector<std::int16_t> expected(in.size());
    lamina::roi::reference::itk_median3x3x3(in.data(), d, expected.data());
    for (const MedianIsa isa : lamina::roi::supported_median_isas()) {
      for (const unsigned threads : {1u, 2u, 3u}) {
        MedianOptions o;
        o.auto_isa = false;
        o.isa = isa;
        o.threads = threads;
        std::vector<std::int16_t> got(in.size(), 12345);
        lamina::roi::median3x3x3(in.data(), d, got.data(), o);
        const long at = first_difference(got, expected);
        ASSERT_EQ(at, -1) << dims_name(d) << " " << lamina::roi::to_string(isa) << " threads "
                          << threads << ": voxel " << at << " is " << got[at] << ", ITK says "
                          << expected[at];
      }
    }
  }
}

TEST(Median, EqualsItkOnAPhantomRoiAndAutoPathIsTheBest) {
  lamina::imaging::PhantomOptions po;
  po.spacing_mm = Eigen::Vector3d(0.5, 0.6, 0.7);
  po.fov_mm = Eigen::Vector3d(30.0, 25.0, 20.0);
  const auto phantom = lamina::imaging::generate_phantom(po);
  const auto expected = lamina::roi::reference::itk_median3x3x3(phantom);
  const auto got = lamina::roi::median3x3x3(phantom);
  ASSERT_EQ(got.dims(), phantom.dims());
  EXPECT_TRUE(std::equal(got.data(), got.data() + got.voxel_count(), expected.data()));
  EXPECT_TRUE(got.origin_mm().isApprox(phantom.origin_mm()));
  EXPECT_EQ(lamina::roi::median_isa_for(phantom.dims(), {}), lamina::roi::best_median_isa());
}

TEST(Median, ConstantAndNarrowVolumesStayExact) {
  // A constant volume is a fixed point; a 1-voxel-thick slab replicates its edges.
  const Dims d{40, 1, 1};
  std::vector<std::int16_t> in(40, -32768), out(40);
  lamina::roi::median3x3x3(in.data(), d, out.data());
  EXPECT_EQ(out, in);
  for (int i = 0; i < 40; ++i) in[i] = static_cast<std::int16_t>(i % 3 == 0 ? 32767 : -5);
  std::vector<std::int16_t> expected(40);
  lamina::roi::reference::itk_median3x3x3(in.data(), d, expected.data());
  lamina::roi::median3x3x3(in.data(), d, out.data());
  EXPECT_EQ(out, expected);
}

TEST(Median, RejectsBadArguments) {
  std::vector<std::int16_t> a(8), b(8);
  EXPECT_THROW(lamina::roi::median3x3x3(a.data(), Dims{0, 2, 2}, b.data()),
               lamina::core::InvalidArgument);
  EXPECT_THROW(lamina::roi::median3x3x3(a.data(), Dims{2, 2, 2}, a.data()),
               lamina::core::InvalidArgument);
  const auto isas = lamina::roi::supported_median_isas();
  EXPECT_EQ(isas.back(), MedianIsa::kScalar);
  if (std::find(isas.begin(), isas.end(), MedianIsa::kAvx512) == isas.end()) {
    MedianOptions o;
    o.auto_isa = false;
    o.isa = MedianIsa::kAvx512;
    EXPECT_THROW(lamina::roi::median3x3x3(a.data(), Dims{2, 2, 2}, b.data(), o),
                 lamina::core::InvalidArgument);
  }
}
