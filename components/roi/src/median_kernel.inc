// The median row kernel, written once and compiled once per instruction set: median.cpp
// includes this file inside a namespace after defining LAMINA_MEDIAN_V (the lane vector type:
// a GCC vector of int16, or int16 itself for the scalar path) and LAMINA_MEDIAN_LANES, under
// `#pragma GCC target(...)` for the AVX paths. Comparisons on GCC vectors are lane-wise, so
// `a < b ? a : b` compiles to one pminsw/vpminsw and the whole kernel is branch-free.
// No include guard: included several times on purpose.

using V = LAMINA_MEDIAN_V;
constexpr std::uint32_t kLanes = LAMINA_MEDIAN_LANES;

static inline V load(const std::int16_t* p) {
  V v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}
static inline void store(std::int16_t* p, V v) { __builtin_memcpy(p, &v, sizeof v); }
static inline V vmin(V a, V b) { return a < b ? a : b; }
static inline V vmax(V a, V b) { return a < b ? b : a; }

// Output rows [row_begin, row_end) of the volume (row r = k * ny + j). scratch holds
// 9 * (nx + 2) values: the sorted (y, z) column of every x, padded by one replicated column on
// each side (ZeroFluxNeumann in x). Requires nx >= kLanes: the last, partial vector of a row
// is recomputed overlapping the previous one rather than read past the row.
static void median_rows(const std::int16_t* in, std::uint32_t nx, std::uint32_t ny, std::uint32_t nz,
                        std::int16_t* out, std::size_t row_begin, std::size_t row_end,
                        std::int16_t* scratch) {
  const std::size_t stride = static_cast<std::size_t>(nx) + 2;
  for (std::size_t r = row_begin; r < row_end; ++r) {
    const std::uint32_t j = static_cast<std::uint32_t>(r % ny);
    const std::uint32_t k = static_cast<std::uint32_t>(r / ny);
    const std::int16_t* rows[9];
    for (int dz = -1, n = 0; dz <= 1; ++dz) {
      const std::int64_t kk = std::clamp<std::int64_t>(std::int64_t{k} + dz, 0, std::int64_t{nz} - 1);
      for (int dy = -1; dy <= 1; ++dy, ++n) {
        const std::int64_t jj = std::clamp<std::int64_t>(std::int64_t{j} + dy, 0, std::int64_t{ny} - 1);
        rows[n] = in + (static_cast<std::size_t>(kk) * ny + static_cast<std::size_t>(jj)) * nx;
      }
    }
    // Pass 1: sort each x's 9 values of the (y, z) neighbourhood.
    for (std::uint32_t x0 = 0;; x0 += kLanes) {
      const std::uint32_t x = std::min(x0, nx - kLanes);
      V v[9];
      for (int n = 0; n < 9; ++n) v[n] = load(rows[n] + x);
#define LAMINA_CE(a, b)             \
  {                                 \
    const V lo = vmin(v[a], v[b]);  \
    v[b] = vmax(v[a], v[b]);        \
    v[a] = lo;                      \
  }
      LAMINA_MEDIAN_SORT9(LAMINA_CE)
#undef LAMINA_CE
      for (int n = 0; n < 9; ++n) store(scratch + n * stride + 1 + x, v[n]);
      if (x0 + kLanes >= nx) break;
    }
    for (int n = 0; n < 9; ++n) {
      std::int16_t* col = scratch + n * stride;
      col[0] = col[1];
      col[nx + 1] = col[nx];
    }
    // Pass 2: median of the sorted columns x-1, x, x+1.
    std::int16_t* out_row = out + r * nx;
    for (std::uint32_t x0 = 0;; x0 += kLanes) {
      const std::uint32_t x = std::min(x0, nx - kLanes);
      V w[27];
      for (int c = 0; c < 3; ++c) {
        for (int n = 0; n < 9; ++n) w[9 * c + n] = load(scratch + n * stride + x + c);
      }
#define LAMINA_CE_BOTH(a, b)        \
  {                                 \
    const V lo = vmin(w[a], w[b]);  \
    w[b] = vmax(w[a], w[b]);        \
    w[a] = lo;                      \
  }
#define LAMINA_CE_MIN(a, b) w[a] = vmin(w[a], w[b]);
#define LAMINA_CE_MAX(a, b) w[b] = vmax(w[a], w[b]);
      LAMINA_MEDIAN_SELECT27(LAMINA_CE_BOTH, LAMINA_CE_MIN, LAMINA_CE_MAX)
#undef LAMINA_CE_BOTH
#undef LAMINA_CE_MIN
#undef LAMINA_CE_MAX
      store(out_row + x, w[LAMINA_MEDIAN_SELECT_OUTPUT]);
      if (x0 + kLanes >= nx) break;
    }
  }
}
