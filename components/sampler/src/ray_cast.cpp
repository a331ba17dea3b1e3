#include "lamina/sampler/ray_cast.hpp"

#include <cmath>

namespace lamina::sampler {

const char* to_string(RayOutcome outcome) {
  switch (outcome) {
    case RayOutcome::Hit:
      return "hit";
    case RayOutcome::NoCrossing:
      return "no_crossing";
    case RayOutcome::StartsInside:
      return "starts_inside";
    case RayOutcome::LeavesVolume:
      return "leaves_volume";
  }
  return "unknown";
}

std::optional<double> trilinear_at_index(const imaging::Volume& v, const Eigen::Vector3d& idx) {
  const auto& d = v.dims();
  double f[3];
  std::uint32_t i0[3];
  for (int a = 0; a < 3; ++a) {
    const double x = idx[a];
    if (!(x >= 0.0) || x > static_cast<double>(d[a] - 1)) return std::nullopt;
    double base = std::floor(x);
    if (base >= static_cast<double>(d[a] - 1)) base = static_cast<double>(d[a] >= 2 ? d[a] - 2 : 0);
    i0[a] = static_cast<std::uint32_t>(base);
    f[a] = d[a] >= 2 ? x - base : 0.0;
  }
  const std::uint32_t i1x = std::min(i0[0] + 1, d[0] - 1), i1y = std::min(i0[1] + 1, d[1] - 1),
                      i1z = std::min(i0[2] + 1, d[2] - 1);
  const double c000 = v(i0[0], i0[1], i0[2]), c100 = v(i1x, i0[1], i0[2]);
  const double c010 = v(i0[0], i1y, i0[2]), c110 = v(i1x, i1y, i0[2]);
  const double c001 = v(i0[0], i0[1], i1z), c101 = v(i1x, i0[1], i1z);
  const double c011 = v(i0[0], i1y, i1z), c111 = v(i1x, i1y, i1z);
  const double c00 = c000 + (c100 - c000) * f[0], c10 = c010 + (c110 - c010) * f[0];
  const double c01 = c001 + (c101 - c001) * f[0], c11 = c011 + (c111 - c011) * f[0];
  const double c0 = c00 + (c10 - c00) * f[1], c1 = c01 + (c11 - c01) * f[1];
  return c0 + (c1 - c0) * f[2];
}

RayHit first_crossing(const imaging::Volume& volume, const Eigen::Vector3d& p0,
                      const Eigen::Vector3d& dir, double length_mm, double iso,
                      const RayCastOptions& o) {
  RayHit hit;
  const Eigen::Vector3d i0 = volume.physical_to_index(p0);
  // Index-space direction per mm of travel: one matrix product for the whole ray.
  const Eigen::Vector3d di = volume.physical_to_index(p0 + dir) - i0;
  const double step_mm = o.step_voxels * volume.spacing_mm().minCoeff();
  auto field = [&](double t) { return trilinear_at_index(volume, i0 + di * t); };

  auto f_start = field(0.0);
  if (!f_start) {
    hit.outcome = RayOutcome::LeavesVolume;
    return hit;
  }
  std::optional<double> f_prev = f_start;
  if (*f_prev >= iso) {
    hit.outcome = RayOutcome::StartsInside;
    return hit;
  }
  double t_prev = 0.0;
  const int steps = static_cast<int>(std::ceil(length_mm / step_mm));
  for (int k = 1; k <= steps; ++k) {
    const double t = std::min(length_mm, k * step_mm);
    const auto f = field(t);
    if (!f) {
      hit.outcome = RayOutcome::LeavesVolume;
      return hit;
    }
    if (*f >= iso) {
      // Bracket [t_prev, t] holds the first rise through iso. Refine on the same field with the
      // Illinois variant of regula falsi: it keeps the bracket (robust like bisection) and
      // converges superlinearly on this smooth field (3-5 evaluations to a micrometre).
      double lo = t_prev, hi = t;
      double glo = *f_prev - iso, ghi = *f - iso;  // glo < 0 <= ghi
      int side = 0;
      for (int iter = 0; iter < 40 && hi - lo > o.tolerance_mm; ++iter) {
        const double mid = ghi > glo ? lo + (-glo) / (ghi - glo) * (hi - lo) : 0.5 * (lo + hi);
        const auto fm = field(mid);
        const double gm = fm ? *fm - iso : 1.0;
        if (gm >= 0.0) {
          hi = mid;
          ghi = gm;
          if (side == +1) glo *= 0.5;
          side = +1;
        } else {
          lo = mid;
          glo = gm;
          if (side == -1) ghi *= 0.5;
          side = -1;
        }
        if (gm == 0.0) break;
      }
      const double t_hit =
          (ghi == 0.0) ? hi : (ghi > glo ? lo + (-glo) / (ghi - glo) * (hi - lo) : hi);
      hit.outcome = RayOutcome::Hit;
      hit.distance_mm = t_hit;
      hit.p_image_mm = p0 + dir * t_hit;
      return hit;
    }
    t_prev = t;
    f_prev = f;
  }
  hit.outcome = RayOutcome::NoCrossing;
  return hit;
}

}  // namespace lamina::sampler
