#include "lamina/planner/surface_grid.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <Eigen/Dense>

#include "lamina/core/errors.hpp"

namespace lamina::planner {

namespace {
std::string cell_name(const SurfaceCell& c) {
  return "cell (row " + std::to_string(c.row) + ", col " + std::to_string(c.col) + ")";
}
}  // namespace

std::size_t SurfaceGrid::usable_count() const {
  return static_cast<std::size_t>(
      std::count_if(cells.begin(), cells.end(), [](const SurfaceCell& c) { return c.usable(); }));
}

void SurfaceGrid::validate() const {
  if (rows == 0 || cols == 0)
    throw core::InvalidArgument("surface grid: rows and cols must be > 0");
  if (cells.size() != static_cast<std::size_t>(rows) * cols) {
    throw core::InvalidArgument("surface grid: " + std::to_string(cells.size()) + " pairs for a " +
                                std::to_string(rows) + " x " + std::to_string(cols) + " grid");
  }
  if (!up_image.allFinite() || up_image.norm() < 1e-9)
    throw core::InvalidArgument("surface grid: up_direction is not a finite non-zero vector");
  const Eigen::Vector3d up = up_image.normalized();
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const auto& c = cells[i];
    if (c.row * cols + c.col != i || c.row >= rows || c.col >= cols) {
      throw core::InvalidArgument("surface grid: pair " + std::to_string(i) + " says row " +
                                  std::to_string(c.row) + ", col " + std::to_string(c.col) +
                                  " (pairs must be row-major)");
    }
    if (c.upper_hit && !c.upper_image_mm.allFinite())
      throw core::InvalidArgument("surface grid: " + cell_name(c) + ": non-finite upper point");
    if (c.lower_hit && !c.lower_image_mm.allFinite())
      throw core::InvalidArgument("surface grid: " + cell_name(c) + ": non-finite lower point");
    if (c.usable() && (c.upper_image_mm - c.lower_image_mm).dot(up) < -1e-6) {
      throw core::InvalidArgument("surface grid: " + cell_name(c) +
                                  ": lower surface point lies above the upper one along N_d");
    }
  }
}

double scallop_height_mm(double r_b, double w) {
  if (!(r_b > 0)) throw core::InvalidArgument("burr radius must be > 0");
  if (w <= 0) return 0.0;
  if (w >= 2 * r_b) return r_b;
  return r_b - std::sqrt(r_b * r_b - 0.25 * w * w);
}

double stepover_for_scallop_mm(double r_b, double tol) {
  if (!(r_b > 0)) throw core::InvalidArgument("burr radius must be > 0");
  if (!(tol > 0) || tol >= r_b)
    throw core::InvalidArgument("scallop tolerance must be in (0, r_b)");
  return 2.0 * std::sqrt(r_b * r_b - (r_b - tol) * (r_b - tol));
}

SurfaceGrid transposed(const SurfaceGrid& g) {
  SurfaceGrid out = g;
  out.rows = g.cols;
  out.cols = g.rows;
  for (std::uint32_t r = 0; r < out.rows; ++r) {
    for (std::uint32_t c = 0; c < out.cols; ++c) {
      SurfaceCell cell = g.at(c, r);
      cell.row = r;
      cell.col = c;
      out.cells[static_cast<std::size_t>(r) * out.cols + c] = cell;
    }
  }
  return out;
}

SurfaceGrid densify_rows(const SurfaceGrid& g, std::uint32_t factor) {
  if (factor == 0 || factor > 64)
    throw core::InvalidArgument("densification factor must be in 1..64, got " +
                                std::to_string(factor));
  if (factor == 1 || g.rows < 2) return g;
  SurfaceGrid out = g;
  out.rows = (g.rows - 1) * factor + 1;
  out.cells.assign(static_cast<std::size_t>(out.rows) * g.cols, SurfaceCell{});
  for (std::uint32_t r = 0; r < out.rows; ++r) {
    const std::uint32_t r0 = std::min(r / factor, g.rows - 1);
    const std::uint32_t r1 = std::min(r0 + 1, g.rows - 1);
    const double t = static_cast<double>(r - r0 * factor) / factor;
    for (std::uint32_t c = 0; c < g.cols; ++c) {
      SurfaceCell& n = out.cells[static_cast<std::size_t>(r) * g.cols + c];
      n.row = r;
      n.col = c;
      const SurfaceCell& a = g.at(r0, c);
      const SurfaceCell& b = g.at(r1, c);
      if (t == 0.0) {
        n.upper_hit = a.upper_hit;
        n.lower_hit = a.lower_hit;
        n.upper_image_mm = a.upper_image_mm;
        n.lower_image_mm = a.lower_image_mm;
        continue;
      }
      n.upper_hit = a.upper_hit && b.upper_hit;
      n.lower_hit = a.lower_hit && b.lower_hit;
      n.upper_image_mm = (1 - t) * a.upper_image_mm + t * b.upper_image_mm;
      n.lower_image_mm = (1 - t) * a.lower_image_mm + t * b.lower_image_mm;
    }
  }
  return out;
}

FloorModel::FloorModel(const SurfaceGrid& grid, double margin_mm)
    : rows_(grid.rows), cols_(grid.cols) {
  grid.validate();
  up_ = grid.up_image.normalized();
  // Any orthonormal lateral basis perpendicular to N_d.
  e1_ = (std::abs(up_.x()) < 0.9 ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitY())
            .cross(up_)
            .normalized();
  e2_ = up_.cross(e1_);
  floor_.assign(grid.cells.size(), std::nullopt);
  // Least squares: lateral (a, b) = offset + A (row, col).
  Eigen::MatrixXd design(static_cast<Eigen::Index>(grid.usable_count()), 3);
  Eigen::MatrixXd lateral(design.rows(), 2);
  Eigen::Index n = 0;
  highest_floor_mm_ = -std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < grid.cells.size(); ++i) {
    const auto& c = grid.cells[i];
    if (!c.usable()) continue;
    const Eigen::Vector3d nls = c.lower_image_mm + margin_mm * up_;
    floor_[i] = nls.dot(up_);
    highest_floor_mm_ = std::max(highest_floor_mm_, *floor_[i]);
    design.row(n) << c.row, c.col, 1.0;
    lateral.row(n) << nls.dot(e1_), nls.dot(e2_);
    ++n;
  }
  Eigen::ColPivHouseholderQR<Eigen::MatrixXd> qr(design);
  if (n < 3 || qr.rank() < 3) {
    throw core::InvalidArgument(
        "surface grid: fewer than three usable pairs spanning both grid directions (" +
        std::to_string(n) + " usable of " + std::to_string(grid.cells.size()) +
        "); no floor can be modelled");
  }
  const Eigen::MatrixXd coef = qr.solve(lateral);  // 3 x 2
  Eigen::Matrix2d A;
  A.col(0) = coef.row(0).transpose();  // d(a, b) / d row
  A.col(1) = coef.row(1).transpose();  // d(a, b) / d col
  lateral_offset_ = coef.row(2).transpose();
  row_step_mm_ = A.col(0).norm();
  col_step_mm_ = A.col(1).norm();
  if (std::abs(A.determinant()) < 1e-9)
    throw core::InvalidArgument("surface grid: the pairs' lateral positions are degenerate");
  lateral_to_grid_ = A.inverse();
}

Eigen::Vector2d FloorModel::grid_coordinates(const Eigen::Vector3d& p) const {
  const Eigen::Vector2d ab(p.dot(e1_), p.dot(e2_));
  return lateral_to_grid_ * (ab - lateral_offset_);
}

double FloorModel::floor_height_mm(const Eigen::Vector3d& p) const {
  const Eigen::Vector2d rc = grid_coordinates(p);
  const double r = std::clamp(rc.x(), 0.0, static_cast<double>(rows_ - 1));
  const double c = std::clamp(rc.y(), 0.0, static_cast<double>(cols_ - 1));
  const auto r0 = static_cast<std::uint32_t>(
      std::min(std::floor(r), static_cast<double>(rows_ > 1 ? rows_ - 2 : 0)));
  const auto c0 = static_cast<std::uint32_t>(
      std::min(std::floor(c), static_cast<double>(cols_ > 1 ? cols_ - 2 : 0)));
  const std::uint32_t r1 = std::min(r0 + 1, rows_ - 1), c1 = std::min(c0 + 1, cols_ - 1);
  const double tr = r - r0, tc = c - c0;
  const std::uint32_t rr[4] = {r0, r0, r1, r1};
  const std::uint32_t cc[4] = {c0, c1, c0, c1};
  const double w[4] = {(1 - tr) * (1 - tc), (1 - tr) * tc, tr * (1 - tc), tr * tc};
  double sum = 0, highest = -std::numeric_limits<double>::infinity();
  bool unknown = false;
  for (int k = 0; k < 4; ++k) {
    const auto& f = floor_[static_cast<std::size_t>(rr[k]) * cols_ + cc[k]];
    if (f) highest = std::max(highest, *f);
    if (w[k] <= 1e-6) continue;  // rounding of the affine fit, not a real neighbour
    if (!f) {
      unknown = true;
      continue;
    }
    sum += w[k] * *f;
  }
  if (!unknown) return sum;
  // Unknown floor is high: the highest known neighbour, or the highest floor anywhere.
  return std::isfinite(highest) ? highest : highest_floor_mm_;
}

}  // namespace lamina::planner
