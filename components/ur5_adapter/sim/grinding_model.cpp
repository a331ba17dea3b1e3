#include "grinding_model.hpp"

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "lamina/core/errors.hpp"

namespace lamina::sim::ur5 {

void GrindingModel::restore(const imaging::Volume& original) {
  *volume_ = original;
  history_next_ = history_count_ = 0;
  force_robot_n_.setZero();
  force_magnitude_n_ = 0;
  last_rate_mg_s_ = 0;
}

GrindingModel::GrindingModel(std::shared_ptr<imaging::Volume> volume, const Eigen::Matrix4d& T,
                             GrindingParams params)
    : volume_(std::move(volume)), params_(params) {
  if (!volume_) throw core::InvalidArgument("grinding model needs a volume");
  if (!(params_.burr_radius_mm > 0) || !(params_.force_time_constant_s > 0) ||
      params_.force_gain_n_per_mg_s < 0) {
    throw core::InvalidArgument(
        "grinding model: burr radius and time constant must be > 0, gain >= 0");
  }
  R_robot_image_ = T.topLeftCorner<3, 3>();
  t_robot_image_mm_ = T.topRightCorner<3, 1>();
  if ((R_robot_image_.transpose() * R_robot_image_ - Eigen::Matrix3d::Identity()).norm() > 1e-6 ||
      std::abs(T(3, 0)) + std::abs(T(3, 1)) + std::abs(T(3, 2)) > 1e-12 ||
      std::abs(T(3, 3) - 1.0) > 1e-12) {
    throw core::InvalidArgument("T_robot_image must be a rigid transform");
  }
  const auto& s = volume_->spacing_mm();
  voxel_volume_mm3_ = s.x() * s.y() * s.z();
}

void GrindingModel::remove_capsule(const Eigen::Vector3d& a_image_mm,
                                   const Eigen::Vector3d& b_image_mm, double& mass_mg,
                                   Eigen::Vector3d& sum_mm) {
  imaging::Volume& v = *volume_;
  const Eigen::Vector3d& s = v.spacing_mm();
  // Index space scaled by the spacing: the direction matrix is orthonormal, so distances there
  // are physical distances, and the voxel centres lie on a plain grid.
  const Eigen::Vector3d a = v.physical_to_index(a_image_mm).cwiseProduct(s);
  const Eigen::Vector3d b = v.physical_to_index(b_image_mm).cwiseProduct(s);
  const Eigen::Vector3d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double r = params_.burr_radius_mm;
  const double r2 = r * r;
  std::int64_t lo[3], hi[3];
  for (int ax = 0; ax < 3; ++ax) {
    lo[ax] = std::max<std::int64_t>(
        0, static_cast<std::int64_t>(std::ceil((std::min(a[ax], b[ax]) - r) / s[ax])));
    hi[ax] = std::min<std::int64_t>(
        static_cast<std::int64_t>(v.dims()[static_cast<std::size_t>(ax)]) - 1,
        static_cast<std::int64_t>(std::floor((std::max(a[ax], b[ax]) + r) / s[ax])));
    if (lo[ax] > hi[ax]) return;
  }
  const double threshold = params_.bone_threshold_hu;
  for (std::int64_t k = lo[2]; k <= hi[2]; ++k) {
    for (std::int64_t j = lo[1]; j <= hi[1]; ++j) {
      for (std::int64_t i = lo[0]; i <= hi[0]; ++i) {
        const Eigen::Vector3d p(static_cast<double>(i) * s.x(), static_cast<double>(j) * s.y(),
                                static_cast<double>(k) * s.z());
        // Closest point of the segment: the swept ball is the capsule around it.
        const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
        if ((p - a - t * ab).squaredNorm() > r2) continue;
        std::int16_t& hu = v(static_cast<std::uint32_t>(i), static_cast<std::uint32_t>(j),
                             static_cast<std::uint32_t>(k));
        if (hu <= threshold) continue;
        const double rho = std::clamp(1.0 + hu / 1000.0, 0.0, 3.0);
        const double m = rho * voxel_volume_mm3_;
        mass_mg += m;
        sum_mm += m * v.index_to_physical(Eigen::Vector3d(
                          static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)));
        hu = params_.removed_value_hu;
        ++removed_voxels_;
      }
    }
  }
}

void GrindingModel::step(const Eigen::Vector3d& prev_m, const Eigen::Vector3d& now_m, double dt) {
  if (!(dt > 0)) return;
  const Eigen::Matrix3d R_image_robot = R_robot_image_.transpose();
  auto to_image = [&](const Eigen::Vector3d& p_m) {
    return Eigen::Vector3d(R_image_robot * (p_m * 1000.0 - t_robot_image_mm_));
  };
  const Eigen::Vector3d a = to_image(prev_m), b = to_image(now_m);
  // The ball swept from a to b is the capsule around the segment: one pass over its bounding
  // box, however far the burr moved this cycle.
  double mass_mg = 0;
  Eigen::Vector3d sum_mm = Eigen::Vector3d::Zero();
  remove_capsule(a, b, mass_mg, sum_mm);
  removed_mass_mg_ += mass_mg;
  // Removal rate = mass removed per mm of travel, averaged over the last voxel size of travel,
  // times this cycle's feed. Mass per cycle comes in bursts (at 2 mm/s a burr crosses a 0.5 mm
  // voxel in 0.25 s, and a whole ring of voxel centres enters it in one cycle), which through the
  // 20 ms lag alone would give force spikes far above the steady value, enough to trip the
  // protective stop. A burr that does not move removes nothing: rate 0 at once.
  const double travel_mm = (b - a).norm();
  const double window_travel_mm = volume_->spacing_mm().maxCoeff();
  history_[history_next_] = {travel_mm, mass_mg, dt};
  history_next_ = (history_next_ + 1) % history_.size();
  history_count_ = std::min(history_count_ + 1, history_.size());
  double travel = 0, mass = 0, time = 0;
  for (std::size_t n = 1; n <= history_count_ && travel < window_travel_mm; ++n) {
    const Cycle& c = history_[(history_next_ + history_.size() - n) % history_.size()];
    if (n > 1 && time + c.dt > kMaxRateWindowS + 1e-12) break;
    travel += c.travel_mm;
    mass += c.mass_mg;
    time += c.dt;
  }
  last_rate_mg_s_ = travel > 0 ? (mass / travel) * (travel_mm / dt) : 0.0;
  if (mass_mg > 0) {
    const Eigen::Vector3d centroid_image = sum_mm / mass_mg;
    const Eigen::Vector3d away_image = b - centroid_image;
    if (away_image.norm() > 1e-9) direction_robot_ = (R_robot_image_ * away_image).normalized();
  }
  const double target = params_.force_gain_n_per_mg_s * last_rate_mg_s_;
  const double alpha = 1.0 - std::exp(-dt / params_.force_time_constant_s);
  force_magnitude_n_ += alpha * (target - force_magnitude_n_);
  force_robot_n_ = force_magnitude_n_ * direction_robot_;
}

}  // namespace lamina::sim::ur5
