#include "lamina/planner/virtual_force.hpp"

#include <algorithm>
#include <cmath>
#include <mutex>
#include <stdexcept>
#include <thread>

#include <Eigen/Dense>

#include "lamina/core/errors.hpp"

namespace lamina::planner {

WeightProfile parse_weight_profile(const std::string& name) {
  if (name == "linear") return WeightProfile::Linear;
  if (name == "uniform") return WeightProfile::Uniform;
  if (name == "gaussian") return WeightProfile::Gaussian;
  throw core::InvalidArgument("weight profile '" + name +
                              "' is not one of linear, uniform, gaussian");
}

const char* to_string(WeightProfile p) {
  switch (p) {
    case WeightProfile::Linear:
      return "linear";
    case WeightProfile::Uniform:
      return "uniform";
    case WeightProfile::Gaussian:
      return "gaussian";
  }
  return "?";
}

void VirtualForceOptions::validate() const {
  if (!(radius_mm > 0) || !std::isfinite(radius_mm))
    throw core::InvalidArgument("virtual force radius_mm must be > 0");
  if (!(threshold >= 0 && threshold <= 1))
    throw core::InvalidArgument("virtual force threshold must be in [0, 1]");
  if (!std::isfinite(sample_step_mm))
    throw core::InvalidArgument("virtual force sample_step_mm must be finite");
  window.validate();
}

namespace {

double weight(WeightProfile p, double r, double R) {
  switch (p) {
    case WeightProfile::Linear:
      return 1.0 - r / R;
    case WeightProfile::Uniform:
      return 1.0;
    case WeightProfile::Gaussian: {
      const double s = 0.5 * R;
      return std::exp(-r * r / (2 * s * s));
    }
  }
  return 0.0;
}

// The voxel axis that carries frame I's axis `axis`, when the direction matrix is a signed
// permutation (-1 otherwise).
int voxel_axis_of(const Eigen::Matrix3d& direction, int axis) {
  for (int v = 0; v < 3; ++v) {
    if (std::abs(std::abs(direction(axis, v)) - 1.0) < 1e-6) return v;
  }
  return -1;
}

bool is_signed_permutation(const Eigen::Matrix3d& d) {
  for (int r = 0; r < 3; ++r) {
    int ones = 0;
    for (int c = 0; c < 3; ++c) {
      const double a = std::abs(d(r, c));
      if (std::abs(a - 1.0) < 1e-6)
        ++ones;
      else if (a > 1e-6)
        return false;
    }
    if (ones != 1) return false;
  }
  return true;
}

}  // namespace

struct VirtualForce::Region {
  Eigen::Vector3i lo = Eigen::Vector3i::Zero();  // voxel index of element 0
  Eigen::Vector3i size = Eigen::Vector3i::Zero();
  std::vector<float> gray;
  std::size_t index(int i, int j, int k) const {
    return (static_cast<std::size_t>(k - lo.z()) * size.y() +
            static_cast<std::size_t>(j - lo.y())) *
               size.x() +
           static_cast<std::size_t>(i - lo.x());
  }
};

VirtualForce::VirtualForce(const imaging::Volume& volume, const VirtualForceOptions& options)
    : volume_(volume), options_(options) {
  options_.validate();
  const double R = options_.radius_mm;
  const Eigen::Matrix3d to_index =
      (volume.direction() * volume.spacing_mm().asDiagonal()).inverse();
  axis_aligned_ = is_signed_permutation(volume.direction()) && options_.sample_step_mm <= 0;
  // Planes through p, each spanned by two axes of frame I: sagittal (y, z), coronal (x, z),
  // transverse (x, y). The centre is a sample of each disc (each disc is its own Eq. 11-12 sum).
  const int planes[3][2] = {{1, 2}, {0, 2}, {0, 1}};
  for (const auto& plane : planes) {
    if (axis_aligned_) {
      const int va = voxel_axis_of(volume.direction(), plane[0]),
                vb = voxel_axis_of(volume.direction(), plane[1]);
      const double sa = volume.spacing_mm()[va], sb = volume.spacing_mm()[vb];
      const int na = static_cast<int>(std::floor(R / sa)),
                nb = static_cast<int>(std::floor(R / sb));
      for (int a = -na; a <= na; ++a) {
        for (int b = -nb; b <= nb; ++b) {
          const double r = std::hypot(a * sa, b * sb);
          if (r > R) continue;
          const double w = weight(options_.profile, r, R);
          if (w <= 0) continue;
          Eigen::Vector3i o = Eigen::Vector3i::Zero();
          o[va] = a;
          o[vb] = b;
          offsets_voxel_.push_back(o);
          offsets_index_.push_back(o.cast<double>());
          weights_.push_back(static_cast<float>(w));
          weight_sum_ += static_cast<float>(w);
        }
      }
    } else {
      const double step =
          options_.sample_step_mm > 0 ? options_.sample_step_mm : volume.spacing_mm().minCoeff();
      const int n = static_cast<int>(std::floor(R / step));
      const Eigen::Vector3d ea = Eigen::Vector3d::Unit(plane[0]),
                            eb = Eigen::Vector3d::Unit(plane[1]);
      for (int a = -n; a <= n; ++a) {
        for (int b = -n; b <= n; ++b) {
          const double r = step * std::hypot(a, b);
          if (r > R) continue;
          const double w = weight(options_.profile, r, R);
          if (w <= 0) continue;
          offsets_index_.push_back(to_index * (step * (a * ea + b * eb)));
          weights_.push_back(static_cast<float>(w));
          weight_sum_ += static_cast<float>(w);
        }
      }
    }
  }
  for (const auto& o : offsets_index_) {
    for (int d = 0; d < 3; ++d)
      reach_[d] = std::max(reach_[d], static_cast<int>(std::ceil(std::abs(o[d]))));
  }
}

VirtualForce::Region VirtualForce::gray_region(const Eigen::Vector3i& lo,
                                               const Eigen::Vector3i& hi) const {
  Region g;
  g.lo = lo;
  g.size = (hi - lo).array() + 1;
  g.gray.assign(static_cast<std::size_t>(g.size.x()) * g.size.y() * g.size.z(), 0.0f);
  const auto& dims = volume_.dims();
  const double lo_hu = options_.window.level - 0.5 * options_.window.width,
               inv_w = 1.0 / options_.window.width;
  const int i0 = std::max(lo.x(), 0), i1 = std::min(hi.x(), static_cast<int>(dims[0]) - 1);
  for (int k = std::max(lo.z(), 0); k <= std::min(hi.z(), static_cast<int>(dims[2]) - 1); ++k) {
    for (int j = std::max(lo.y(), 0); j <= std::min(hi.y(), static_cast<int>(dims[1]) - 1); ++j) {
      const std::int16_t* src =
          volume_.data() + volume_.linear_index(static_cast<std::uint32_t>(i0),
                                                static_cast<std::uint32_t>(j),
                                                static_cast<std::uint32_t>(k));
      float* dst = g.gray.data() + g.index(i0, j, k);
      for (int i = i0; i <= i1; ++i) {
        double v = std::clamp((src[i - i0] - lo_hu) * inv_w, 0.0, 1.0);
        if (v > options_.threshold) v = 1.0;  // the paper's sensitivity control for cortical bone
        dst[i - i0] = static_cast<float>(v);
      }
    }
  }
  return g;
}

double VirtualForce::direct_at(const Region& g, const Eigen::Vector3d& c) const {
  double s = 0;
  const std::size_t sy = static_cast<std::size_t>(g.size.x()),
                    sz = sy * static_cast<std::size_t>(g.size.y());
  for (std::size_t k = 0; k < offsets_index_.size(); ++k) {
    const Eigen::Vector3d q = c + offsets_index_[k];
    const double fx = std::floor(q.x()), fy = std::floor(q.y()), fz = std::floor(q.z());
    const double tx = q.x() - fx, ty = q.y() - fy, tz = q.z() - fz;
    const float* v =
        g.gray.data() + g.index(static_cast<int>(fx), static_cast<int>(fy), static_cast<int>(fz));
    const double c00 = v[0] + tx * (v[1] - v[0]);
    const double c10 = v[sy] + tx * (v[sy + 1] - v[sy]);
    const double c01 = v[sz] + tx * (v[sz + 1] - v[sz]);
    const double c11 = v[sz + sy] + tx * (v[sz + sy + 1] - v[sz + sy]);
    const double c0 = c00 + ty * (c10 - c00), c1 = c01 + ty * (c11 - c01);
    s += weights_[k] * (c0 + tz * (c1 - c0));
  }
  return s / weight_sum_;
}

double VirtualForce::at(const Eigen::Vector3d& p) const {
  return at(std::vector<Eigen::Vector3d>{p}, 1, true).front();
}

std::vector<double> VirtualForce::at(const std::vector<Eigen::Vector3d>& points, unsigned threads,
                                     bool direct) const {
  std::vector<double> out(points.size(), 0.0);
  if (points.empty()) return out;
  // Continuous indices and their bounding box; far outside the volume there is only air.
  std::vector<Eigen::Vector3d> idx(points.size());
  Eigen::Vector3i lo = Eigen::Vector3i::Constant(std::numeric_limits<int>::max());
  Eigen::Vector3i hi = Eigen::Vector3i::Constant(std::numeric_limits<int>::min());
  const auto& dims = volume_.dims();
  const Eigen::Vector3d limit(dims[0], dims[1], dims[2]);
  std::vector<char> inside(points.size(), 0);
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!points[i].allFinite())
      throw core::InvalidArgument("virtual force at a non-finite point (index " +
                                  std::to_string(i) + ")");
    idx[i] = volume_.physical_to_index(points[i]);
    const Eigen::Vector3d margin = reach_.cast<double>().array() + 2.0;
    if ((idx[i].array() < -margin.array()).any() ||
        (idx[i].array() > (limit + margin).array()).any())
      continue;  // all air
    inside[i] = 1;
    const Eigen::Vector3i f = idx[i].array().floor().cast<int>();
    lo = lo.cwiseMin(f);
    hi = hi.cwiseMax(f + Eigen::Vector3i::Ones());
  }
  if (lo.x() > hi.x()) return out;
  const Region g =
      gray_region(lo - reach_ - Eigen::Vector3i::Ones(), hi + reach_ + Eigen::Vector3i::Ones());
  unsigned t = threads ? threads : std::max(1u, std::thread::hardware_concurrency());
  auto parallel = [&](std::size_t count, const auto& body) {
    const unsigned n =
        static_cast<unsigned>(std::min<std::size_t>(t, std::max<std::size_t>(1, count / 32)));
    if (n <= 1) {
      body(0, count);
      return;
    }
    std::vector<std::thread> pool;
    for (unsigned w = 0; w < n; ++w)
      pool.emplace_back([&, w] { body(count * w / n, count * (w + 1) / n); });
    for (auto& th : pool) th.join();
  };
  const Eigen::Vector3i span = hi - lo + Eigen::Vector3i::Ones();
  const double region_voxels = static_cast<double>(span.x()) * span.y() * span.z();
  if (!axis_aligned_ || direct || static_cast<double>(points.size()) * 8.0 < region_voxels) {
    parallel(points.size(), [&](std::size_t b, std::size_t e) {
      for (std::size_t i = b; i < e; ++i) out[i] = inside[i] ? direct_at(g, idx[i]) : 0.0;
    });
    return out;
  }
  // The field F(x) = sum_k w_k G(x + o_k) on the voxels [lo, hi], slab by slab; then F_v(p) is
  // F's trilinear interpolation at p (the samples share p's trilinear weights).
  Region field;
  field.lo = lo;
  field.size = span;
  field.gray.assign(static_cast<std::size_t>(span.x()) * span.y() * span.z(), 0.0f);
  parallel(static_cast<std::size_t>(span.z()), [&](std::size_t kb, std::size_t ke) {
    for (std::size_t k = kb; k < ke; ++k) {
      const int z = lo.z() + static_cast<int>(k);
      for (int y = lo.y(); y <= hi.y(); ++y) {
        float* dst = field.gray.data() + field.index(lo.x(), y, z);
        for (std::size_t tap = 0; tap < offsets_voxel_.size(); ++tap) {
          const auto& o = offsets_voxel_[tap];
          const float w = weights_[tap];
          const float* src = g.gray.data() + g.index(lo.x() + o.x(), y + o.y(), z + o.z());
          for (int x = 0; x < span.x(); ++x) dst[x] += w * src[x];
        }
      }
    }
  });
  const std::size_t sy = static_cast<std::size_t>(span.x()),
                    sz = sy * static_cast<std::size_t>(span.y());
  for (std::size_t i = 0; i < points.size(); ++i) {
    if (!inside[i]) continue;
    const Eigen::Vector3d& q = idx[i];
    const double fx = std::floor(q.x()), fy = std::floor(q.y()), fz = std::floor(q.z());
    const double tx = q.x() - fx, ty = q.y() - fy, tz = q.z() - fz;
    const float* v = field.gray.data() +
                     field.index(static_cast<int>(fx), static_cast<int>(fy), static_cast<int>(fz));
    const double c00 = v[0] + tx * (v[1] - v[0]);
    const double c10 = v[sy] + tx * (v[sy + 1] - v[sy]);
    const double c01 = v[sz] + tx * (v[sz + 1] - v[sz]);
    const double c11 = v[sz + sy] + tx * (v[sz + sy + 1] - v[sz + sy]);
    const double c0 = c00 + ty * (c10 - c00), c1 = c01 + ty * (c11 - c01);
    out[i] = (c0 + tz * (c1 - c0)) / weight_sum_;
  }
  return out;
}

}  // namespace lamina::planner
