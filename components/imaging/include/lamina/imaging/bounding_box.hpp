// The surgeon's bounding box (METHOD.md §2): six bounds in box coordinates plus an affine
// T_image_box (translation, rotation, unequal scaling; not necessarily rigid) that maps box
// coordinates into physical image coordinates (frame I, LPS, mm). A physical point P is inside
// iff T_image_box^-1 * P lies within the bounds (faces included). The box +z face is the
// "upper" face (lights cast along -z_box onto the upper lamina surface), the -z face the lower.
// File format: docs/BOX_FORMAT.md.
#pragma once

#include <Eigen/Core>

#include <array>
#include <string>

#include "lamina/core/errors.hpp"

namespace lamina::imaging {

struct BoundingBox {
  std::string box_id;
  std::array<double, 6> bounds_mm{};  // xs xe ys ye zs ze, box coordinates
  Eigen::Matrix4d T_image_box = Eigen::Matrix4d::Identity();

  // Throws core::InvalidArgument naming the reason: empty box_id, NaN/inf bounds, xe <= xs
  // (likewise y, z), non-finite or singular T_image_box, last row not (0 0 0 1).
  void validate() const;

  // Inclusive containment of a physical image point. Computes the inverse each call; for
  // per-voxel loops use BoxMembership, which caches it.
  bool contains(const Eigen::Vector3d& p_image_mm) const;

  Eigen::Matrix4d T_box_image() const;
  // Unit vector along the box +z axis in the image frame (N_d of METHOD §5 when the pairs come
  // from this box): the image of e_z under the linear part of T_image_box, normalised.
  Eigen::Vector3d z_axis_image() const;
  // The 8 corners in image coordinates, corner c has x = bounds[c&1], y = bounds[2+((c>>1)&1)],
  // z = bounds[4+((c>>2)&1)].
  std::array<Eigen::Vector3d, 8> corners_image_mm() const;
};

// Caches T_box_image for many containment tests against one (validated) box.
class BoxMembership {
 public:
  explicit BoxMembership(const BoundingBox& box);
  bool contains(const Eigen::Vector3d& p_image_mm) const;
  Eigen::Vector3d to_box(const Eigen::Vector3d& p_image_mm) const;

 private:
  Eigen::Matrix3d A_box_image_;
  Eigen::Vector3d t_box_image_;
  std::array<double, 6> bounds_mm_;
};

// JSON in the box.json format of docs/BOX_FORMAT.md. Parsing validates the box; errors are
// core::InvalidArgument naming `source` (a file name or "<string>") and the field.
std::string box_to_json(const BoundingBox& box);
BoundingBox box_from_json(const std::string& json_text, const std::string& source = "<string>");
void save_box_json(const BoundingBox& box, const std::string& path);
// Throws std::runtime_error if the file cannot be read, core::InvalidArgument if it is not a
// valid box (message names the file and the field).
BoundingBox load_box_json(const std::string& path);

}  // namespace lamina::imaging
