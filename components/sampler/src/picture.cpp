#include "lamina/sampler/picture.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace lamina::sampler {

namespace {

Eigen::Vector3d apply(const Eigen::Matrix4d& T, const Eigen::Vector3d& p) {
  return T.topLeftCorner<3, 3>() * p + T.topRightCorner<3, 1>();
}

// One panel: the box plane spanned by box axis `axis` (0 = x, 1 = y) and z, at the other axis'
// coordinate `fixed`. Pixel (c, r) <-> box (u, z) with u growing right and z growing up.
struct Panel {
  int axis;
  double fixed;
  double u0, u1, z0, z1;
  double units_per_px;  // box units (not mm when T_image_box scales)
  double mm_per_unit;   // physical length of one box unit along the panel's horizontal axis
  int width() const { return static_cast<int>(std::ceil((u1 - u0) / units_per_px)) + 1; }
  int height() const { return static_cast<int>(std::ceil((z1 - z0) / units_per_px)) + 1; }
  Eigen::Vector3d box_point(double u, double z) const {
    return axis == 0 ? Eigen::Vector3d(u, fixed, z) : Eigen::Vector3d(fixed, u, z);
  }
  cv::Point2d pixel(double u, double z) const {
    return {(u - u0) / units_per_px, (z1 - z) / units_per_px};
  }
};

cv::Mat render(const imaging::Volume& v, const imaging::BoundingBox& box, const imaging::Window& w,
               const Panel& p, int margin_px) {
  cv::Mat img(p.height() + 2 * margin_px, p.width() + 2 * margin_px, CV_8UC3,
              cv::Scalar(30, 30, 30));
  for (int r = 0; r < p.height(); ++r) {
    for (int c = 0; c < p.width(); ++c) {
      const double u = p.u0 + c * p.units_per_px, z = p.z1 - r * p.units_per_px;
      const double value = v.sample_trilinear(apply(box.T_image_box, p.box_point(u, z)), -1000.0);
      const auto g = static_cast<unsigned char>(std::lround(255.0 * w.gray(value)));
      img.at<cv::Vec3b>(r + margin_px, c + margin_px) = cv::Vec3b(g, g, g);
    }
  }
  return img;
}

cv::Point shift(const cv::Point2d& p, int m) {
  return {static_cast<int>(std::lround(p.x)) + m, static_cast<int>(std::lround(p.y)) + m};
}

void draw(cv::Mat& img, const imaging::BoundingBox& box, const SurfaceSamples& s, const Panel& p,
          int m, const std::string& title) {
  const Eigen::Matrix4d T_box_image = box.T_box_image();
  const auto& b = box.bounds_mm;
  const cv::Scalar face(255, 200, 0), ray(160, 160, 160), upper(60, 220, 60), lower(60, 60, 230),
      miss(0, 140, 255);
  cv::rectangle(img, shift(p.pixel(p.u0, b[5]), m), shift(p.pixel(p.u1, b[4]), m), face, 1);
  for (const auto& c : s.cells) {
    const Eigen::Vector3d lu = apply(T_box_image, c.upper_light_image_mm);
    const double u = p.axis == 0 ? lu.x() : lu.y();
    const double other = p.axis == 0 ? lu.y() : lu.x();
    if (std::abs(other - p.fixed) > 1e-6) continue;  // only the lights in this plane
    auto end_z = [&](const SurfaceHit& h, double fallback) {
      return h.hit() ? apply(T_box_image, h.p_image_mm).z() : fallback;
    };
    cv::line(img, shift(p.pixel(u, b[5]), m), shift(p.pixel(u, end_z(c.upper, b[4])), m), ray, 1);
    cv::line(img, shift(p.pixel(u, b[4]), m), shift(p.pixel(u, end_z(c.lower, b[5])), m), ray, 1);
    auto mark = [&](const SurfaceHit& h, double light_z, const cv::Scalar& colour) {
      if (h.hit()) {
        cv::circle(img, shift(p.pixel(u, end_z(h, 0)), m), 4, colour, 2, cv::LINE_AA);
      } else {
        const cv::Point q = shift(p.pixel(u, light_z), m);
        cv::line(img, q + cv::Point(-5, -5), q + cv::Point(5, 5), miss, 2);
        cv::line(img, q + cv::Point(-5, 5), q + cv::Point(5, -5), miss, 2);
      }
    };
    mark(c.upper, b[5], upper);
    mark(c.lower, b[4], lower);
  }
  cv::putText(img, title, {m, m - 8}, cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(255, 255, 255), 1,
              cv::LINE_AA);
  // 1 mm scale bar, bottom left.
  const int y = img.rows - m / 2, x = m,
            len = static_cast<int>(std::lround(1.0 / p.mm_per_unit / p.units_per_px));
  cv::line(img, {x, y}, {x + len, y}, cv::Scalar(255, 255, 255), 2);
  cv::putText(img, "1 mm", {x + len + 6, y + 5}, cv::FONT_HERSHEY_SIMPLEX, 0.45,
              cv::Scalar(255, 255, 255), 1, cv::LINE_AA);
}

}  // namespace

void save_samples_picture(const imaging::Volume& volume, const imaging::BoundingBox& box,
                          const SurfaceSamples& s, const imaging::Window& window,
                          const std::string& png_path) {
  const auto& b = box.bounds_mm;
  if (s.cells.empty()) throw std::runtime_error("no samples to draw");
  // Box units per pixel so that the taller panel is ~420 px high.
  const double units_per_px = std::max({b[1] - b[0], b[3] - b[2], b[5] - b[4]}) / 420.0;
  const Eigen::Matrix3d A = box.T_image_box.topLeftCorner<3, 3>();
  const auto& mid_row = s.cells[(s.rows / 2) * s.cols];
  const auto& mid_col = s.cells[s.cols / 2];
  const Eigen::Matrix4d T_box_image = box.T_box_image();
  const Eigen::Vector3d row_light = apply(T_box_image, mid_row.upper_light_image_mm);
  const Eigen::Vector3d col_light = apply(T_box_image, mid_col.upper_light_image_mm);
  const Panel xz{0, row_light.y(), b[0], b[1], b[4], b[5], units_per_px, A.col(0).norm()};
  const Panel yz{1, col_light.x(), b[2], b[3], b[4], b[5], units_per_px, A.col(1).norm()};
  const int m = 40;
  cv::Mat a = render(volume, box, window, xz, m), c = render(volume, box, window, yz, m);
  draw(a, box, s, xz, m, "x-z, row " + std::to_string(s.rows / 2));
  draw(c, box, s, yz, m, "y-z, column " + std::to_string(s.cols / 2));
  const int legend = 28;
  const int h = std::max(a.rows, c.rows) + legend;
  cv::Mat out(h, std::max(a.cols + c.cols, 480), CV_8UC3, cv::Scalar(30, 30, 30));
  const std::string text =
      "green: upper surface Q_m   red: lower surface Q_n   orange x: miss   (" +
      std::to_string(s.hits_upper()) + "+" + std::to_string(s.hits_lower()) + " hits of " +
      std::to_string(2 * s.cells.size()) + " rays)";
  cv::putText(out, text, {10, h - 10}, cv::FONT_HERSHEY_SIMPLEX, 0.42, cv::Scalar(255, 255, 255), 1,
              cv::LINE_AA);
  a.copyTo(out(cv::Rect(0, 0, a.cols, a.rows)));
  c.copyTo(out(cv::Rect(a.cols, 0, c.cols, c.rows)));
  if (!cv::imwrite(png_path, out))
    throw std::runtime_error("cannot write picture '" + png_path + "'");
}

}  // namespace lamina::sampler
