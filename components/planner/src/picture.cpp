#include "lamina/planner/picture.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Geometry>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

namespace lamina::planner {

namespace {

// BGR.
const cv::Scalar kText(230, 230, 230), kUpper(60, 220, 60), kLower(40, 150, 255),
    kFloor(40, 40, 230), kAxis(120, 120, 120);

cv::Scalar layer_colour(std::uint32_t layer, std::uint32_t count) {
  // Yellow (contact layer) to magenta (the floor), in BGR.
  const double t = count > 1 ? static_cast<double>(layer) / (count - 1) : 0.0;
  return cv::Scalar(40 + 200 * t, 220 - 180 * t, 250 - 20 * t);
}

void save(const cv::Mat& img, const std::string& path) {
  bool ok = false;
  try {
    ok = cv::imwrite(path, img);
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok) throw std::runtime_error("cannot write picture '" + path + "'");
}

void text(cv::Mat& img, const std::string& s, cv::Point at, double scale = 0.45,
          cv::Scalar colour = kText) {
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
}

std::string num(double v, int digits) {
  char b[32];
  std::snprintf(b, sizeof b, "%.*f", digits, v);
  return b;
}

// One plot panel: x = path length (mm), y = value in [y0, y1].
void plot_panel(cv::Mat& img, cv::Rect area, const std::vector<double>& x,
                const std::vector<double>& y, const std::vector<std::uint32_t>& layer,
                std::uint32_t layers, double y0, double y1, const std::string& title) {
  cv::rectangle(img, area, kAxis, 1);
  const double x1 = x.empty() ? 1.0 : std::max(1e-9, x.back());
  auto px = [&](double xv, double yv) {
    return cv::Point(area.x + static_cast<int>(std::lround(xv / x1 * (area.width - 1))),
                     area.y + area.height - 1 -
                         static_cast<int>(std::lround((yv - y0) / (y1 - y0) * (area.height - 1))));
  };
  for (int k = 0; k <= 4; ++k) {
    const double yv = y0 + (y1 - y0) * k / 4.0;
    cv::line(img, px(0, yv), px(x1, yv), cv::Scalar(60, 60, 60), 1);
    text(img, num(yv, 2), px(0, yv) + cv::Point(-48, 4), 0.4);
  }
  for (std::size_t i = 1; i < x.size(); ++i) {
    if (layer[i] != layer[i - 1])
      cv::line(img, px(x[i], y0), px(x[i], y1), cv::Scalar(80, 80, 80), 1);
    cv::line(img, px(x[i - 1], y[i - 1]), px(x[i], y[i]), layer_colour(layer[i], layers), 1,
             cv::LINE_AA);
  }
  text(img, title, cv::Point(area.x + 6, area.y + 16));
}

}  // namespace

void save_profile_picture(const Plan& plan, const std::string& path) {
  const auto& w = plan.waypoints();
  std::vector<double> x, speed, fv;
  std::vector<std::uint32_t> layer;
  double s = 0;
  for (std::size_t i = 0; i < w.size(); ++i) {
    if (i > 0) s += (w[i].tip_image_mm - w[i - 1].tip_image_mm).norm();
    x.push_back(s);
    speed.push_back(w[i].speed_mm_s);
    fv.push_back(w[i].virtual_force);
    layer.push_back(w[i].layer);
  }
  cv::Mat img(560, 1100, CV_8UC3, cv::Scalar(25, 25, 25));
  const auto& v = plan.options.velocity;
  const std::string mode = v.mode == VelocityMode::Constant
                               ? "constant " + num(v.constant_speed_mm_s, 1) + " mm/s"
                               : "image-driven, C_m " + num(v.c_m, 2);
  text(img,
       "plan " + plan.plan_hash.substr(0, 25) + "  " + std::to_string(w.size()) + " waypoints, " +
           std::to_string(plan.path.layer_count) + " layers, " + mode,
       cv::Point(60, 22), 0.5);
  plot_panel(img, cv::Rect(60, 40, 1010, 220), x, speed, layer, plan.path.layer_count, v.v_min_mm_s,
             v.v_max_mm_s,
             "speed (mm/s), v_min " + num(v.v_min_mm_s, 1) + " .. v_max " + num(v.v_max_mm_s, 1));
  plot_panel(img, cv::Rect(60, 290, 1010, 220), x, fv, layer, plan.path.layer_count, 0.0, 1.0,
             "virtual force F_v (R " + num(plan.options.force.radius_mm, 2) + " mm, t " +
                 num(plan.options.force.threshold, 2) + ")");
  text(img,
       "path length (mm): 0 .. " + num(s, 1) +
           "; colour = layer (yellow contact .. magenta floor); grey lines = layer switch",
       cv::Point(60, 540), 0.45);
  save(img, path);
}

void save_layers_picture(const imaging::Volume& volume, const Plan& plan,
                         const imaging::Window& window, const std::string& path) {
  const SurfaceGrid& g = plan.planning_grid;
  const Eigen::Vector3d up = plan.up_image.normalized();
  auto lateral = [&](const Eigen::Vector3d& v) { return Eigen::Vector3d(v - v.dot(up) * up); };
  // Grid directions from the sampled upper points.
  Eigen::Vector3d col_dir = Eigen::Vector3d::Zero(), row_dir = Eigen::Vector3d::Zero();
  for (std::uint32_t r = 0; r < g.rows; ++r) {
    for (std::uint32_t c = 0; c < g.cols; ++c) {
      const auto& a = g.at(r, c);
      if (!a.usable()) continue;
      if (c + 1 < g.cols && g.at(r, c + 1).usable())
        col_dir += lateral(g.at(r, c + 1).upper_image_mm - a.upper_image_mm);
      if (r + 1 < g.rows && g.at(r + 1, c).usable())
        row_dir += lateral(g.at(r + 1, c).upper_image_mm - a.upper_image_mm);
    }
  }
  if (col_dir.norm() < 1e-9)
    col_dir =
        (std::abs(up.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY()).cross(up);
  col_dir = lateral(col_dir).normalized();
  row_dir = up.cross(col_dir).normalized() * (row_dir.dot(up.cross(col_dir)) < 0 ? -1.0 : 1.0);

  const std::uint32_t mid_row = g.rows / 2, mid_col = g.cols / 2;
  double h0 = 1e300, h1 = -1e300;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  int n = 0;
  for (const auto& c : g.cells) {
    if (!c.usable()) continue;
    h0 = std::min(h0, c.lower_image_mm.dot(up));
    h1 = std::max(h1, c.upper_image_mm.dot(up));
    centre += c.upper_image_mm;
    ++n;
  }
  if (n == 0) throw std::runtime_error("no usable surface pairs to draw");
  centre /= n;
  h0 -= 3.0;
  h1 += 3.0;

  struct Section {
    std::string title;
    Eigen::Vector3d u;       // horizontal axis
    Eigen::Vector3d origin;  // a point on the section plane
    bool along_row;          // true: the cells of mid_row; false: the cells of mid_col
  };
  auto anchor = [&](bool along_row) {
    for (const auto& c : g.cells) {
      if (c.usable() && (along_row ? c.row == mid_row : c.col == mid_col)) return c.upper_image_mm;
    }
    return centre;
  };
  const Section sections[2] = {
      {"along a pass (grid row " + std::to_string(mid_row) + ")", col_dir, anchor(true), true},
      {"across the passes (grid column " + std::to_string(mid_col) + ")", row_dir, anchor(false),
       false}};
  const double mm_per_px = 0.05;
  std::vector<cv::Mat> panels;
  for (const auto& s : sections) {
    double u0 = 1e300, u1 = -1e300;
    for (const auto& c : g.cells) {
      if (!c.usable()) continue;
      const double u = (c.upper_image_mm - s.origin).dot(s.u);
      u0 = std::min(u0, u);
      u1 = std::max(u1, u);
    }
    u0 -= 3.0;
    u1 += 3.0;
    const int W = static_cast<int>(std::ceil((u1 - u0) / mm_per_px)) + 1,
              H = static_cast<int>(std::ceil((h1 - h0) / mm_per_px)) + 1;
    const int top = 30, left = 10;
    cv::Mat img(H + top + 40, std::max(W + 2 * left, 400), CV_8UC3, cv::Scalar(25, 25, 25));
    const double o_h = s.origin.dot(up);
    auto point_at = [&](double u, double h) {
      return Eigen::Vector3d(s.origin + (u - (0.0)) * s.u + (h - o_h) * up);
    };
    for (int r = 0; r < H; ++r) {
      for (int c = 0; c < W; ++c) {
        const double value =
            volume.sample_trilinear(point_at(u0 + c * mm_per_px, h1 - r * mm_per_px), -1000.0);
        const auto gray = static_cast<unsigned char>(std::lround(255.0 * window.gray(value)));
        img.at<cv::Vec3b>(r + top, c + left) = cv::Vec3b(gray, gray, gray);
      }
    }
    auto pixel = [&](const Eigen::Vector3d& p) {
      const double u = (p - s.origin).dot(s.u), h = p.dot(up);
      return cv::Point(left + static_cast<int>(std::lround((u - u0) / mm_per_px)),
                       top + static_cast<int>(std::lround((h1 - h) / mm_per_px)));
    };
    // The sampled surfaces of this row / column.
    std::vector<cv::Point> us, ls, nls;
    for (const auto& c : g.cells) {
      if (!c.usable() || (s.along_row ? c.row != mid_row : c.col != mid_col)) continue;
      us.push_back(pixel(c.upper_image_mm));
      ls.push_back(pixel(c.lower_image_mm));
      nls.push_back(pixel(c.lower_image_mm + plan.options.layers.margin_mm * up));
    }
    cv::polylines(img, us, false, kUpper, 1, cv::LINE_AA);
    cv::polylines(img, ls, false, kLower, 1, cv::LINE_AA);
    cv::polylines(img, nls, false, kFloor, 2, cv::LINE_AA);
    // Waypoints of that planning-grid row or column, by layer.
    const auto& w = plan.waypoints();
    const std::uint32_t plan_row = mid_row;
    for (std::size_t i = 0; i < w.size(); ++i) {
      if (w[i].cell == kNoCell) continue;
      const std::uint32_t row = w[i].cell / g.cols, col = w[i].cell % g.cols;
      if (s.along_row ? row != plan_row : col != mid_col) continue;
      cv::circle(img, pixel(w[i].tip_image_mm), 3, layer_colour(w[i].layer, plan.path.layer_count),
                 cv::FILLED, cv::LINE_AA);
    }
    text(img, s.title, cv::Point(left, 20));
    const cv::Point bar(left + 10, top + H + 22);
    cv::line(img, bar, bar + cv::Point(static_cast<int>(5.0 / mm_per_px), 0), kText, 2);
    text(img, "5 mm", bar + cv::Point(static_cast<int>(5.0 / mm_per_px) + 8, 5));
    panels.push_back(img);
  }
  const int H = std::max(panels[0].rows, panels[1].rows) + 60;
  cv::Mat out(H, std::max(panels[0].cols + panels[1].cols + 10, 1000), CV_8UC3,
              cv::Scalar(25, 25, 25));
  panels[0].copyTo(out(cv::Rect(0, 0, panels[0].cols, panels[0].rows)));
  panels[1].copyTo(out(cv::Rect(panels[0].cols + 10, 0, panels[1].cols, panels[1].rows)));
  text(out,
       "green US (upper surface), orange LS (lower), red NLS = LS + M (the floor, M " +
           num(plan.options.layers.margin_mm, 2) + " mm)",
       cv::Point(10, H - 36), 0.45);
  text(out,
       "dots: waypoints by layer (yellow contact .. magenta floor), " +
           std::to_string(plan.path.layer_count) + " layers, stepover " +
           num(plan.plan_stepover_mm, 2) + " mm, scallop " + num(plan.plan_scallop_mm, 3) + " mm",
       cv::Point(10, H - 14), 0.45);
  save(out, path);
}

}  // namespace lamina::planner
