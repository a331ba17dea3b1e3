#include "lamina/registration/pivot.hpp"

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include <cmath>
#include <limits>
#include <sstream>

#include "lamina/registration/errors.hpp"
#include "lamina/registration/rigid.hpp"

namespace lamina::registration {

namespace {

constexpr double kPi = 3.14159265358979323846;

std::string fmt(double v) {
  std::ostringstream os;
  os.precision(4);
  os << v;
  return os.str();
}

Eigen::Vector3d rotation_vector(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.axis() * aa.angle();
}

void check_poses(const std::vector<ToolPoseSample>& poses, const PivotOptions& options) {
  const std::size_t min_poses = std::max<std::size_t>(options.min_poses, 4);
  if (poses.size() < min_poses) {
    throw RegistrationError("poses", "needs at least " + std::to_string(min_poses) +
                                         " poses, got " + std::to_string(poses.size()));
  }
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const auto& s = poses[i];
    if (!s.R_ref_tool.allFinite() || !s.p_tool_in_ref_mm.allFinite()) {
      throw RegistrationError("poses",
                              "pose " + std::to_string(i) + " has a non-finite value (NaN or inf)");
    }
    const double ortho = (s.R_ref_tool.transpose() * s.R_ref_tool - Eigen::Matrix3d::Identity())
                             .cwiseAbs()
                             .maxCoeff();
    if (ortho > 1e-6 || s.R_ref_tool.determinant() < 0.0) {
      throw RegistrationError(
          "poses", "pose " + std::to_string(i) + " orientation is not a rotation matrix");
    }
  }
}

// Chordal L2 mean orientation: the rotation nearest (Frobenius) to the sum of the matrices.
Eigen::Matrix3d mean_orientation(const std::vector<ToolPoseSample>& poses) {
  Eigen::Matrix3d sum = Eigen::Matrix3d::Zero();
  for (const auto& s : poses) sum += s.R_ref_tool;
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(sum, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d D = Eigen::Matrix3d::Identity();
  if ((svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0) D(2, 2) = -1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

Eigen::MatrixXd ls_matrix(const std::vector<ToolPoseSample>& poses) {
  Eigen::MatrixXd A(3 * poses.size(), 6);
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const auto r = static_cast<Eigen::Index>(3 * i);
    A.block<3, 3>(r, 0) = poses[i].R_ref_tool;
    A.block<3, 3>(r, 3) = -Eigen::Matrix3d::Identity();
  }
  return A;
}

void fill_residuals(const std::vector<ToolPoseSample>& poses, PivotCalibration& out) {
  out.residuals_mm.clear();
  for (const auto& s : poses) {
    out.residuals_mm.push_back(
        (s.R_ref_tool * out.t_tool_tip_mm + s.p_tool_in_ref_mm - out.pivot_in_ref_mm).norm());
  }
  out.residual_rms_mm = rms(out.residuals_mm);
}

}  // namespace

const char* to_string(PivotMethod method) {
  return method == PivotMethod::kLeastSquares ? "least_squares" : "sphere_iteration";
}

PivotMethod pivot_method_from_string(const std::string& name) {
  if (name == "least_squares") return PivotMethod::kLeastSquares;
  if (name == "sphere_iteration") return PivotMethod::kSphereIteration;
  throw RegistrationError(
      "method", "must be \"least_squares\" or \"sphere_iteration\", got \"" + name + "\"");
}

double generalised_jaccard(const Eigen::Vector3d& u, const Eigen::Vector3d& v) {
  const double uv = u.dot(v);
  const double den =
      u.squaredNorm() + v.squaredNorm() - uv;  // = |u - v|^2 + u.v >= 0.5(|u|^2 + |v|^2)
  return den > 0.0 ? uv / den : 0.0;
}

PoseDiversity assess_pose_diversity(const std::vector<ToolPoseSample>& poses,
                                    const PivotOptions& options) {
  check_poses(poses, options);
  PoseDiversity d;
  const Eigen::Matrix3d R_mean = mean_orientation(poses);
  std::vector<Eigen::Vector3d> u;
  for (const auto& s : poses) {
    u.push_back(rotation_vector(options.jaccard_relative_to_mean
                                    ? Eigen::Matrix3d(R_mean.transpose() * s.R_ref_tool)
                                    : s.R_ref_tool));
  }
  d.max_jaccard = -std::numeric_limits<double>::infinity();
  d.min_pair_angle_deg = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < poses.size(); ++i) {
    for (std::size_t j = i + 1; j < poses.size(); ++j) {
      const double J = generalised_jaccard(u[i], u[j]);
      if (J > d.max_jaccard) {
        d.max_jaccard = J;
        d.jaccard_pair[0] = i;
        d.jaccard_pair[1] = j;
      }
      const double angle =
          Eigen::AngleAxisd(poses[i].R_ref_tool.transpose() * poses[j].R_ref_tool).angle() * 180.0 /
          kPi;
      if (angle < d.min_pair_angle_deg) {
        d.min_pair_angle_deg = angle;
        d.angle_pair[0] = i;
        d.angle_pair[1] = j;
      }
    }
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(ls_matrix(poses));
  const auto& sv = svd.singularValues();
  d.condition_number =
      sv[sv.size() - 1] > 0.0 ? sv[0] / sv[sv.size() - 1] : std::numeric_limits<double>::infinity();
  return d;
}

PivotCalibration calibrate_pivot(const std::vector<ToolPoseSample>& poses, PivotMethod method,
                                 const PivotOptions& options) {
  PivotCalibration out;
  out.method = method;
  out.diversity = assess_pose_diversity(poses, options);
  const auto& d = out.diversity;
  if (d.max_jaccard > options.max_jaccard) {
    throw RegistrationError("poses", "poses " + std::to_string(d.jaccard_pair[0]) + " and " +
                                         std::to_string(d.jaccard_pair[1]) +
                                         " are too similar: Jaccard " + fmt(d.max_jaccard) + " > " +
                                         fmt(options.max_jaccard) + "; tilt the tool differently");
  }
  if (d.min_pair_angle_deg < options.min_pair_angle_deg) {
    throw RegistrationError("poses", "poses " + std::to_string(d.angle_pair[0]) + " and " +
                                         std::to_string(d.angle_pair[1]) + " differ by only " +
                                         fmt(d.min_pair_angle_deg) + " deg (minimum " +
                                         fmt(options.min_pair_angle_deg) + " deg)");
  }
  if (!(d.condition_number <= options.max_condition_number)) {
    throw RegistrationError("poses", "least-squares system is ill-conditioned (condition number " +
                                         fmt(d.condition_number) + " > " +
                                         fmt(options.max_condition_number) +
                                         "); rotate about more than one axis");
  }

  const double n = static_cast<double>(poses.size());
  if (method == PivotMethod::kLeastSquares) {
    const Eigen::MatrixXd A = ls_matrix(poses);
    Eigen::VectorXd b(3 * poses.size());
    for (std::size_t i = 0; i < poses.size(); ++i)
      b.segment<3>(static_cast<Eigen::Index>(3 * i)) = -poses[i].p_tool_in_ref_mm;
    const Eigen::VectorXd x = A.jacobiSvd(Eigen::ComputeThinU | Eigen::ComputeThinV).solve(b);
    out.t_tool_tip_mm = x.head<3>();
    out.pivot_in_ref_mm = x.tail<3>();
  } else {
    Points positions;
    for (const auto& s : poses) positions.push_back(s.p_tool_in_ref_mm);
    const Eigen::Vector3d spread = principal_spread_mm(positions);
    const double ratio = spread[0] > 0.0 ? spread[2] / spread[0] : 0.0;
    if (ratio < options.min_position_spread_ratio) {
      throw RegistrationError(
          "poses", "sphere iteration: the tool positions are nearly coplanar (spread ratio " +
                       fmt(ratio) + " < " + fmt(options.min_position_spread_ratio) +
                       "), so the sphere centre is undetermined; vary the tilt or use "
                       "least_squares");
    }
    Eigen::Vector3d p_mean = Eigen::Vector3d::Zero();
    for (const auto& s : poses) p_mean += s.p_tool_in_ref_mm;
    p_mean /= n;
    Eigen::Vector3d c = p_mean;
    out.converged = false;
    for (int k = 0; k < options.max_iterations; ++k) {
      double mean_length = 0.0;
      Eigen::Vector3d mean_direction = Eigen::Vector3d::Zero();
      for (const auto& s : poses) {
        const Eigen::Vector3d delta = c - s.p_tool_in_ref_mm;
        const double length = delta.norm();
        if (length <= 0.0) {
          throw RegistrationError("poses",
                                  "sphere iteration: the estimate coincides with a tool position");
        }
        mean_length += length;
        mean_direction += delta / length;
      }
      mean_length /= n;
      mean_direction /= n;
      const Eigen::Vector3d next = p_mean + mean_length * mean_direction;
      const double step = (next - c).norm();
      c = next;
      out.iterations = k + 1;
      if (step < options.tolerance_mm) {
        out.converged = true;
        break;
      }
    }
    Eigen::Vector3d t = Eigen::Vector3d::Zero();
    for (const auto& s : poses) t += s.R_ref_tool.transpose() * (c - s.p_tool_in_ref_mm);
    out.t_tool_tip_mm = t / n;
    out.pivot_in_ref_mm = c;
  }
  fill_residuals(poses, out);
  return out;
}

}  // namespace lamina::registration
