#include "margin.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "lamina/core/errors.hpp"

namespace lamina::tools {

namespace {

Eigen::Vector3d apply(const Eigen::Matrix4d& T, const Eigen::Vector3d& p) {
  return T.topLeftCorner<3, 3>() * p + T.topRightCorner<3, 1>();
}

// First t in [t0, t1] along p(t) where f crosses `level` in the direction `rising` (true: from
// below to above), refined by bisection; nullopt when there is none.
template <class F>
std::optional<double> crossing(const F& f, double t0, double t1, double step, double level,
                               bool rising) {
  double prev_t = t0, prev = f(t0);
  auto past = [&](double v) { return rising ? v >= level : v <= level; };
  if (past(prev)) return t0;
  for (double t = t0 + step; t <= t1 + 1e-12; t += step) {
    const double v = f(t);
    if (past(v)) {
      double a = prev_t, b = t;
      for (int i = 0; i < 30; ++i) {
        const double m = 0.5 * (a + b);
        (past(f(m)) ? b : a) = m;
      }
      return 0.5 * (a + b);
    }
    prev_t = t;
    prev = v;
  }
  return std::nullopt;
}

void stats(const std::vector<double>& v, double& mean, double& sd) {
  mean = sd = 0;
  if (v.empty()) return;
  for (double x : v) mean += x;
  mean /= static_cast<double>(v.size());
  for (double x : v) sd += (x - mean) * (x - mean);
  sd = v.size() > 1 ? std::sqrt(sd / static_cast<double>(v.size() - 1)) : 0.0;
}

}  // namespace

void limit_to_points(MarginOptions& o, const imaging::BoundingBox& box,
                     const std::vector<Eigen::Vector3d>& points) {
  if (points.empty()) throw core::InvalidArgument("margin: no cut waypoints to measure under");
  const Eigen::Matrix4d T_box_image = box.T_box_image();
  o.x0 = o.y0 = 1e9;
  o.x1 = o.y1 = -1e9;
  for (const auto& p : points) {
    const Eigen::Vector3d q = apply(T_box_image, p);
    o.x0 = std::min(o.x0, q.x());
    o.x1 = std::max(o.x1, q.x());
    o.y0 = std::min(o.y0, q.y());
    o.y1 = std::max(o.y1, q.y());
  }
}

MarginResult measure_margin(const imaging::Volume& before, const imaging::Volume& after,
                            const imaging::BoundingBox& box, const MarginOptions& o,
                            const imaging::PhantomModel* truth) {
  box.validate();
  const auto& b = box.bounds_mm;
  const Eigen::Matrix4d& T = box.T_image_box;
  const Eigen::Vector3d up = T.topLeftCorner<3, 3>().col(2);
  const double mm_per_unit_z = up.norm();
  MarginResult r;
  const double xa = std::max(b[0], o.x0), xb = std::min(b[1], o.x1), ya = std::max(b[2], o.y0),
               yb = std::min(b[3], o.y1);
  if (!(xb > xa) || !(yb > ya))
    throw core::InvalidArgument("margin: the measurement rectangle is empty");
  r.nx = static_cast<int>(std::floor((xb - xa) / o.step_mm)) + 1;
  r.ny = static_cast<int>(std::floor((yb - ya) / o.step_mm)) + 1;
  std::vector<double> values, truth_values;
  const double step = o.march_mm / mm_per_unit_z;
  for (int j = 0; j < r.ny; ++j) {
    for (int i = 0; i < r.nx; ++i) {
      MarginSample s;
      s.x_box = xa + i * o.step_mm;
      s.y_box = ya + j * o.step_mm;
      auto point = [&](double z) { return apply(T, Eigen::Vector3d(s.x_box, s.y_box, z)); };
      auto hu_before = [&](double z) { return before.sample_trilinear(point(z), -1000.0); };
      auto hu_after = [&](double z) { return after.sample_trilinear(point(z), -1000.0); };
      // Lower surface: the first rise through the bone isoline going up from the box bottom;
      // upper surface before: the same going down from the top.
      const auto lower = crossing(hu_before, b[4], b[5], step, o.bone_isovalue_hu, true);
      const auto upper = crossing([&](double t) { return hu_before(b[5] - (t - b[4])); }, b[4],
                                  b[5], step, o.bone_isovalue_hu, true);
      if (lower && upper) {
        const double z_upper = b[5] - (*upper - b[4]);
        // Top of what is left: going up from inside the lower cortex, the first fall to air in
        // the volume after. No air below the original upper surface: not ground here.
        const auto top = crossing(hu_after, *lower + 0.1 / mm_per_unit_z,
                                  z_upper + 0.2 / mm_per_unit_z, step, o.air_hu, false);
        if (top && *top < z_upper - 0.05 / mm_per_unit_z) {
          s.measured = true;
          s.margin_mm = (*top - *lower) * mm_per_unit_z;
          values.push_back(s.margin_mm);
          if (truth) {
            const Eigen::Vector3d a = truth->image_to_anat(point(*top));
            if (truth->lamina_exists_at(a.x(), a.y())) {
              s.margin_truth_mm = a.z() - truth->lower_surface_z(a.x(), a.y());
              truth_values.push_back(s.margin_truth_mm);
            }
          }
        }
      }
      r.samples.push_back(s);
    }
  }
  r.measured = values.size();
  if (!values.empty()) {
    stats(values, r.mean, r.stddev);
    std::vector<double> sorted = values;
    std::sort(sorted.begin(), sorted.end());
    r.min = sorted.front();
    r.max = sorted.back();
    r.p05 = sorted[static_cast<std::size_t>(0.05 * (sorted.size() - 1))];
    r.p95 = sorted[static_cast<std::size_t>(0.95 * (sorted.size() - 1))];
  }
  stats(truth_values, r.truth_mean, r.truth_stddev);
  return r;
}

void save_margin_picture(const MarginResult& r, double target, const std::string& path) {
  const int cell = 12, left = 20, top = 40, bar_w = 20;
  const int W = std::max(r.nx * cell + 2 * left + 120, 760), H = r.ny * cell + top + 60;
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(25, 25, 25));
  cv::Mat scale(1, 256, CV_8UC1);
  for (int k = 0; k < 256; ++k) scale.at<unsigned char>(0, k) = static_cast<unsigned char>(k);
  cv::Mat colours;
  cv::applyColorMap(scale, colours, cv::COLORMAP_JET);
  auto colour = [&](double m) {
    const double t = std::clamp((m - (target - 0.5)) / 1.0, 0.0, 1.0);
    const auto c = colours.at<cv::Vec3b>(0, static_cast<int>(std::lround(255 * t)));
    return cv::Scalar(c[0], c[1], c[2]);
  };
  for (int j = 0; j < r.ny; ++j) {
    for (int i = 0; i < r.nx; ++i) {
      const auto& s = r.samples[static_cast<std::size_t>(j * r.nx + i)];
      const cv::Rect rc(left + i * cell, top + (r.ny - 1 - j) * cell, cell - 1, cell - 1);
      cv::rectangle(img, rc, s.measured ? colour(s.margin_mm) : cv::Scalar(70, 70, 70), cv::FILLED);
    }
  }
  const int bx = left + r.nx * cell + 30;
  for (int k = 0; k < r.ny * cell; ++k) {
    const double m = target + 0.5 - static_cast<double>(k) / (r.ny * cell) * 1.0;
    cv::line(img, {bx, top + k}, {bx + bar_w, top + k}, colour(m));
  }
  char buf[128];
  std::snprintf(buf, sizeof buf, "%.2f", target + 0.5);
  cv::putText(img, buf, {bx + bar_w + 4, top + 10}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
              cv::Scalar(230, 230, 230));
  std::snprintf(buf, sizeof buf, "%.2f", target - 0.5);
  cv::putText(img, buf, {bx + bar_w + 4, top + r.ny * cell}, cv::FONT_HERSHEY_SIMPLEX, 0.4,
              cv::Scalar(230, 230, 230));
  std::snprintf(buf, sizeof buf,
                "bone left above the lower surface (mm), target M = %.2f; grey: not ground",
                target);
  cv::putText(img, buf, {left, 22}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(230, 230, 230));
  std::snprintf(buf, sizeof buf,
                "%zu positions, %.2f mm apart: mean %.3f, sd %.3f, min %.3f, max %.3f mm",
                r.measured, r.samples.size() > 1 ? r.samples[1].x_box - r.samples[0].x_box : 0.0,
                r.mean, r.stddev, r.min, r.max);
  cv::putText(img, buf, {left, H - 20}, cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(230, 230, 230));
  if (!cv::imwrite(path, img)) throw std::runtime_error("cannot write picture '" + path + "'");
}

}  // namespace lamina::tools
