// The only translation unit that includes PCL.
#include "lamina/registration/icp.hpp"

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>
#include <pcl/registration/icp.h>

#include <cmath>
#include <limits>

#include "lamina/registration/errors.hpp"

namespace lamina::registration {

IcpResult icp_register(const Points& source_points, const Points& target_points,
                       const Eigen::Isometry3d& initial_T_target_source,
                       const IcpOptions& options) {
  check_point_set(source_points, "source_points_mm");
  check_point_set(target_points, "target_points_mm");
  if (!initial_T_target_source.matrix().allFinite())
    throw RegistrationError("initial", "has a non-finite entry");
  if (options.max_iterations < 1) throw RegistrationError("options", "max_iterations must be >= 1");

  // PCL works in float: express both sets about the target centroid so that coordinates of a
  // few hundred mm do not cost precision, and compose the shift back afterwards.
  Eigen::Vector3d shift = Eigen::Vector3d::Zero();
  for (const auto& p : target_points) shift += p;
  shift /= static_cast<double>(target_points.size());
  Eigen::Isometry3d T_shift = Eigen::Isometry3d::Identity();
  T_shift.translation() = -shift;

  pcl::PointCloud<pcl::PointXYZ>::Ptr source(new pcl::PointCloud<pcl::PointXYZ>);
  pcl::PointCloud<pcl::PointXYZ>::Ptr target(new pcl::PointCloud<pcl::PointXYZ>);
  for (const auto& p : source_points)
    source->push_back(pcl::PointXYZ(float(p.x()), float(p.y()), float(p.z())));
  for (const auto& p : target_points) {
    const Eigen::Vector3d q = p - shift;
    target->push_back(pcl::PointXYZ(float(q.x()), float(q.y()), float(q.z())));
  }
  pcl::IterativeClosestPoint<pcl::PointXYZ, pcl::PointXYZ> icp;
  icp.setInputSource(source);
  icp.setInputTarget(target);
  icp.setMaximumIterations(options.max_iterations);
  icp.setEuclideanFitnessEpsilon(options.euclidean_fitness_epsilon_mm2);
  icp.setTransformationEpsilon(options.transformation_epsilon);
  icp.setMaxCorrespondenceDistance(options.max_correspondence_distance_mm);
  const Eigen::Matrix4f guess = (T_shift * initial_T_target_source).matrix().cast<float>();
  pcl::PointCloud<pcl::PointXYZ> aligned;
  icp.align(aligned, guess);
  if (!icp.hasConverged()) {
    throw RegistrationError("source_points_mm",
                            "ICP did not converge (no correspondences within " +
                                std::to_string(options.max_correspondence_distance_mm) +
                                " mm of the initial guess?)");
  }
  Eigen::Isometry3d T_shifted(icp.getFinalTransformation().cast<double>());
  // Re-orthonormalise the float rotation so that callers get a rigid transform.
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(T_shifted.linear(),
                                              Eigen::ComputeFullU | Eigen::ComputeFullV);
  T_shifted.linear() = svd.matrixU() * svd.matrixV().transpose();
  IcpResult out;
  out.T_target_source = T_shift.inverse() * T_shifted;
  out.converged = true;
  double sum = 0.0;
  for (const auto& p : source_points) {
    const Eigen::Vector3d q = out.T_target_source * p;
    double best = std::numeric_limits<double>::infinity();
    for (const auto& t : target_points) best = std::min(best, (q - t).squaredNorm());
    sum += best;
  }
  out.rms_closest_point_mm = std::sqrt(sum / static_cast<double>(source_points.size()));
  return out;
}

}  // namespace lamina::registration
