#include "lamina/planner/virtual_force.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <mutex>
#include <thread>

#include <Eigen/Dense>

namespace lamina::planner {

WeightProfile parse_weight_profile(const std::string& name) {
  if (name == "linear") return WeightProfile::Linear;
  if (name == "uniform") return WeightProfile::Uniform;
  if (name == "gaussian") return WeightProfile::Gaussian;
  throw std::invalid_argument("weight profile '" + name + "' is not one of linear, uniform, gaussian");
}

const char* to_string(WeightProfile p) {
  switch (p) {
    case WeightProfile::Linear: return "linear";
    case WeightProfile::Uniform: return "uniform";
    case WeightProfile::Gaussian: return "gaussian";
  }
  return "?";
}

void VirtualForceOptions::validate() const {
  if (!(radius_mm > 0) || !std::isfinite(radius_mm)) throw std::invalid_argument("virtual force radius_mm must be > 0");
  if (!(threshold >= 0 && threshold <= 1)) throw std::invalid_argument("virtual force threshold must be in [0, 1]");
  if (!std::isfinite(sample_step_mm)) throw std::invalid_argument("virtual force sample_step_mm must be finite");
  window.validate();
}

namespace {
double weight(WeightProfile p, double r, double R) {
  switch (p) {
    case WeightProfile::Linear: return 1.0 - r / R;
    case WeightProfile::Uniform: return 1.0;
    case WeightProfile::Gaussian: {
      const double s = 0.5 * R;
      return std::exp(-r * r / (2 * s * s));
    }
  }
  return 0.0;
}
}  // namespace

VirtualForce::VirtualForce(const imaging::Volume& volume, const VirtualForceOptions& options)
    : volume_(volume), options_(options) {
  options_.validate();
  const double step = options_.sample_step_mm > 0 ? options_.sample_step_mm : volume.spacing_mm().minCoeff();
  const double R = options_.radius_mm;
  const int n = static_cast<int>(std::floor(R / step));
  // Physical disc offsets in the three anatomical planes of frame I; the centre once per disc
  // (each disc is its own Eq. 11-12 sum, the three are added).
  const Eigen::Matrix3d to_index = (volume.direction() * volume.spacing_mm().asDiagonal()).inverse();
  const Eigen::Vector3d axes[3][2] = {{Eigen::Vector3d::UnitY(), Eigen::Vector3d::UnitZ()},   // sagittal (normal x)
                                      {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitZ()},   // coronal (normal y)
                                      {Eigen::Vector3d::UnitX(), Eigen::Vector3d::UnitY()}};  // transverse (normal z)
  for (const auto& plane : axes) {
    for (int a = -n; a <= n; ++a) {
      for (int b = -n; b <= n; ++b) {
        const double r = step * std::hypot(a, b);
        if (r > R) continue;
        const double w = weight(options_.profile, r, R);
        if (w <= 0) continue;
        const Eigen::Vector3d offset_mm = step * (a * plane[0] + b * plane[1]);
        offsets_index_.push_back(to_index * offset_mm);
        weights_.push_back(w);
        weight_sum_ += w;
      }
    }
  }
}

double VirtualForce::at(const Eigen::Vector3d& p) const {
  if (!p.allFinite()) throw std::invalid_argument("virtual force at a non-finite point");
  const Eigen::Vector3d centre = volume_.physical_to_index(p);
  const auto& dims = volume_.dims();
  const std::int16_t* data = volume_.data();
  const double lo = options_.window.level - 0.5 * options_.window.width;
  const double inv_w = 1.0 / options_.window.width;
  const std::size_t sx = 1, sy = dims[0], sz = static_cast<std::size_t>(dims[0]) * dims[1];
  double s = 0;
  for (std::size_t k = 0; k < offsets_index_.size(); ++k) {
    const Eigen::Vector3d q = centre + offsets_index_[k];
    const double fx = std::floor(q.x()), fy = std::floor(q.y()), fz = std::floor(q.z());
    // Outside the volume (or its last voxel layer, where trilinear has no neighbour) is air: 0.
    if (fx < 0 || fy < 0 || fz < 0 || fx + 1 >= dims[0] || fy + 1 >= dims[1] || fz + 1 >= dims[2]) continue;
    const double tx = q.x() - fx, ty = q.y() - fy, tz = q.z() - fz;
    const std::int16_t* v = data + static_cast<std::size_t>(fz) * sz + static_cast<std::size_t>(fy) * sy + static_cast<std::size_t>(fx);
    const double c00 = v[0] + tx * (v[sx] - v[0]);
    const double c10 = v[sy] + tx * (v[sy + sx] - v[sy]);
    const double c01 = v[sz] + tx * (v[sz + sx] - v[sz]);
    const double c11 = v[sz + sy] + tx * (v[sz + sy + sx] - v[sz + sy]);
    const double c0 = c00 + ty * (c10 - c00);
    const double c1 = c01 + ty * (c11 - c01);
    const double hu = c0 + tz * (c1 - c0);
    double g = std::clamp((hu - lo) * inv_w, 0.0, 1.0);
    if (g > options_.threshold) g = 1.0;  // the paper's sensitivity control for cortical bone
    s += weights_[k] * g;
  }
  return weight_sum_ > 0 ? s / weight_sum_ : 0.0;
}

std::vector<double> VirtualForce::at(const std::vector<Eigen::Vector3d>& points, unsigned threads) const {
  std::vector<double> out(points.size(), 0.0);
  unsigned t = threads ? threads : std::max(1u, std::thread::hardware_concurrency());
  t = static_cast<unsigned>(std::min<std::size_t>(t, std::max<std::size_t>(1, points.size() / 64)));
  if (t <= 1) {
    for (std::size_t i = 0; i < points.size(); ++i) out[i] = at(points[i]);
    return out;
  }
  std::vector<std::thread> pool;
  std::exception_ptr error;
  std::mutex error_mutex;
  for (unsigned w = 0; w < t; ++w) {
    pool.emplace_back([&, w] {
      try {
        for (std::size_t i = w; i < points.size(); i += t) out[i] = at(points[i]);
      } catch (...) {
        std::lock_guard<std::mutex> lock(error_mutex);
        error = std::current_exception();
      }
    });
  }
  for (auto& th : pool) th.join();
  if (error) std::rethrow_exception(error);
  return out;
}

}  // namespace lamina::planner
