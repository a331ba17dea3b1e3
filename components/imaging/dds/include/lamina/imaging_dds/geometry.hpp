// Eigen geometry to and from the common IDL types (lamina::Vector3, lamina::Transform4).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "common.h"

namespace lamina::imaging {

inline lamina::Vector3 vector_to_idl(const Eigen::Vector3d& v) {
  lamina::Vector3 o;
  o.x(v.x());
  o.y(v.y());
  o.z(v.z());
  return o;
}

inline Eigen::Vector3d vector_from_idl(const lamina::Vector3& v) { return {v.x(), v.y(), v.z()}; }

// Row-major, as the IDL says (m[4 * row + col]).
inline void transform_to_idl(const Eigen::Matrix4d& M, lamina::Transform4& out) {
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) out.m()[static_cast<size_t>(4 * r + c)] = M(r, c);
}

inline Eigen::Matrix4d transform_from_idl(const lamina::Transform4& t) {
  Eigen::Matrix4d M;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) M(r, c) = t.m()[static_cast<size_t>(4 * r + c)];
  return M;
}

}  // namespace lamina::imaging
