// The planner's input: the light grid's surface pairs (METHOD §3) as plain data, the floor the
// plan must stay above (NLS, METHOD §5) as a continuous model over the grid, and stepover
// densification against scallops. No DDS: the glue and the CLI convert into these types.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace lamina::planner {

// One light-grid cell: Q_m[i] (upper) and Q_n[i] (lower) in frame I, or misses.
struct SurfaceCell {
  std::uint32_t row = 0;
  std::uint32_t col = 0;
  bool upper_hit = false;
  bool lower_hit = false;
  Eigen::Vector3d upper_image_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d lower_image_mm = Eigen::Vector3d::Zero();
  bool usable() const { return upper_hit && lower_hit; }
};

struct SurfaceGrid {
  std::string volume_id;
  std::string box_id;
  std::uint32_t box_revision = 0;
  std::uint32_t rows = 0;  // along box y; a pass runs along a row (over the columns)
  std::uint32_t cols = 0;  // along box x
  Eigen::Vector3d up_image = Eigen::Vector3d::UnitZ();  // N_d, lower -> upper surface, frame I
  std::vector<SurfaceCell> cells;                       // row-major, index = row * cols + col

  const SurfaceCell& at(std::uint32_t row, std::uint32_t col) const {
    return cells[row * cols + col];
  }
  std::size_t usable_count() const;
  // Throws core::InvalidArgument naming the first problem: a size that does not match rows x
  // cols, a cell whose row/col disagree with its place, a non-finite or zero N_d, a hit with a
  // non-finite point, a lower point above its upper point along N_d.
  void validate() const;
};

// Scallop (ridge) height left between two ball-end passes of radius r_b at stepover w:
// h = r_b - sqrt(r_b^2 - (w/2)^2); a stepover of 2 r_b or more leaves an uncut strip, and the
// returned height is then r_b (at least; the strip's own height is the layer's).
double scallop_height_mm(double burr_radius_mm, double stepover_mm);
// The largest stepover whose scallop stays at or under tolerance_mm (0 < tolerance < r_b).
double stepover_for_scallop_mm(double burr_radius_mm, double tolerance_mm);

// The grid with rows and columns exchanged (cell (r, c) becomes (c, r)): passes run along
// rows, and the planner turns the grid so that they run along its longer edge (fewer turns).
SurfaceGrid transposed(const SurfaceGrid& grid);

// The surfaces between grid rows, interpolated bilinearly (METHOD §5, "beyond the paper"):
// factor - 1 new rows between every two rows, so the stepover becomes 1/factor of the grid's.
// A new cell is usable only when every original cell it is interpolated from is. factor 1 gives
// the grid unchanged. Throws core::InvalidArgument for factor 0 or above 64.
SurfaceGrid densify_rows(const SurfaceGrid& grid, std::uint32_t factor);

// The margin-lifted floor NLS = LS + M N_d (METHOD §5) as a height field over the grid: a point's
// lateral position (perpendicular to N_d) maps to fractional grid coordinates through an affine
// fit of the usable cells, and the floor there is the bilinear interpolation of the four
// neighbouring cells' floor heights. Where a neighbour is a miss, the highest known neighbour is
// taken (unknown floor is treated as high, never as low); outside the grid the border cells are
// used. Heights are along N_d in frame I.
class FloorModel {
 public:
  // Throws core::InvalidArgument when fewer than three usable cells span the grid (no lateral
  // frame can be fitted).
  FloorModel(const SurfaceGrid& grid, double margin_mm);

  double height_along_up_mm(const Eigen::Vector3d& p_image_mm) const { return p_image_mm.dot(up_); }
  // Floor height under p along N_d.
  double floor_height_mm(const Eigen::Vector3d& p_image_mm) const;
  // Signed distance of p above the floor along N_d (negative: below the floor).
  double clearance_mm(const Eigen::Vector3d& p_image_mm) const {
    return height_along_up_mm(p_image_mm) - floor_height_mm(p_image_mm);
  }
  // Fractional (row, col) of p.
  Eigen::Vector2d grid_coordinates(const Eigen::Vector3d& p_image_mm) const;
  // Physical lateral step of one row and of one column (mm).
  double row_spacing_mm() const { return row_step_mm_; }
  double col_spacing_mm() const { return col_step_mm_; }
  double highest_floor_mm() const { return highest_floor_mm_; }
  const Eigen::Vector3d& up() const { return up_; }

 private:
  std::uint32_t rows_ = 0, cols_ = 0;
  Eigen::Vector3d up_, e1_, e2_;
  Eigen::Matrix2d lateral_to_grid_;  // (a, b) - offset -> (row, col)
  Eigen::Vector2d lateral_offset_;
  std::vector<std::optional<double>> floor_;  // per cell, along N_d
  double row_step_mm_ = 0, col_step_mm_ = 0;
  double highest_floor_mm_ = 0;
};

}  // namespace lamina::planner
