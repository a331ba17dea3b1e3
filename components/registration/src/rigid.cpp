#include "lamina/registration/rigid.hpp"

#include <Eigen/SVD>

#include <cmath>
#include <sstream>

#include "lamina/registration/errors.hpp"

namespace lamina::registration {

namespace {

Eigen::Vector3d centroid(const Points& points) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  for (const auto& p : points) sum += p;
  return sum / static_cast<double>(points.size());
}

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(4);
  os << v;
  return os.str();
}

}  // namespace

Eigen::Vector3d principal_spread_mm(const Points& points) {
  if (points.empty()) return Eigen::Vector3d::Zero();
  const Eigen::Vector3d c = centroid(points);
  Eigen::MatrixXd centred(points.size(), 3);
  for (std::size_t k = 0; k < points.size(); ++k)
    centred.row(static_cast<Eigen::Index>(k)) = (points[k] - c).transpose();
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(centred);
  return svd.singularValues() / std::sqrt(static_cast<double>(points.size()));
}

void check_point_set(const Points& points, const std::string& field, const PointSetLimits& limits) {
  if (points.size() < 3) {
    throw RegistrationError(field, "needs at least 3 points to fix a rigid transform, got " +
                                       std::to_string(points.size()));
  }
  for (std::size_t k = 0; k < points.size(); ++k) {
    if (!points[k].allFinite()) {
      throw RegistrationError(
          field, "point " + std::to_string(k) + " has a non-finite coordinate (NaN or inf)");
    }
  }
  for (std::size_t a = 0; a < points.size(); ++a) {
    for (std::size_t b = a + 1; b < points.size(); ++b) {
      const double d = (points[a] - points[b]).norm();
      if (d < limits.min_separation_mm) {
        throw RegistrationError(field, "points " + std::to_string(a) + " and " + std::to_string(b) +
                                           " coincide (" + fmt(d) + " mm apart, minimum " +
                                           fmt(limits.min_separation_mm) + " mm)");
      }
    }
  }
  const Eigen::Vector3d s = principal_spread_mm(points);
  const double ratio = s[0] > 0.0 ? s[1] / s[0] : 0.0;
  if (ratio < limits.min_singular_ratio) {
    throw RegistrationError(field, "points are (nearly) collinear: spread ratio s2/s1 = " +
                                       fmt(ratio) + " < " + fmt(limits.min_singular_ratio) +
                                       "; the rotation about their line is undetermined");
  }
}

Eigen::Isometry3d fit_rigid_unchecked(const Points& source, const Points& target) {
  const Eigen::Vector3d cs = centroid(source);
  const Eigen::Vector3d ct = centroid(target);
  Eigen::Matrix3d H = Eigen::Matrix3d::Zero();  // sum (s - cs)(t - ct)^T
  for (std::size_t k = 0; k < source.size(); ++k)
    H += (source[k] - cs) * (target[k] - ct).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(H, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d& U = svd.matrixU();
  const Eigen::Matrix3d& V = svd.matrixV();
  // Reflection fix (Umeyama): if V U^T is a reflection, flip the axis of the smallest singular
  // value, which costs the least in the objective.
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((V * U.transpose()).determinant() < 0.0) D(2, 2) = -1.0;
  const Eigen::Matrix3d R = V * D * U.transpose();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = ct - R * cs;
  return T;
}

Points transform_points(const Eigen::Isometry3d& T_target_source, const Points& source) {
  Points out;
  out.reserve(source.size());
  for (const auto& p : source) out.push_back(T_target_source * p);
  return out;
}

std::vector<double> residuals_mm(const Eigen::Isometry3d& T_target_source, const Points& source,
                                 const Points& target) {
  std::vector<double> r(source.size());
  for (std::size_t k = 0; k < source.size(); ++k)
    r[k] = (T_target_source * source[k] - target[k]).norm();
  return r;
}

double rms(const std::vector<double>& values) {
  if (values.empty()) return 0.0;
  double sum = 0.0;
  for (double v : values) sum += v * v;
  return std::sqrt(sum / static_cast<double>(values.size()));
}

PairedRegistration register_paired_points(const Points& source, const Points& target,
                                          const PointSetLimits& limits,
                                          const std::string& source_field,
                                          const std::string& target_field) {
  check_point_set(source, source_field, limits);
  check_point_set(target, target_field, limits);
  if (source.size() != target.size()) {
    throw RegistrationError(target_field,
                            "has " + std::to_string(target.size()) + " points but " + source_field +
                                " has " + std::to_string(source.size()) + "; pairs go by index");
  }
  PairedRegistration out;
  out.T_target_source = fit_rigid_unchecked(source, target);
  out.residuals_mm = residuals_mm(out.T_target_source, source, target);
  out.fre_mm = rms(out.residuals_mm);
  return out;
}

}  // namespace lamina::registration
