#include "lamina/imaging/bounding_box.hpp"

#include <Eigen/Dense>
#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "lamina/core/errors.hpp"

namespace lamina::imaging {
namespace {

// Points on a face may come back from the inverse transform a few ulps outside.
constexpr double kContainsToleranceMm = 1e-9;

const char* const kAxisNames[3] = {"x", "y", "z"};

bool within(const std::array<double, 6>& b, const Eigen::Vector3d& q) {
  for (int a = 0; a < 3; ++a) {
    if (!(q[a] >= b[2 * a] - kContainsToleranceMm && q[a] <= b[2 * a + 1] + kContainsToleranceMm)) {
      return false;
    }
  }
  return true;
}

}  // namespace

void BoundingBox::validate() const {
  if (box_id.empty()) {
    throw core::InvalidArgument("BoundingBox: box_id is empty");
  }
  for (int i = 0; i < 6; ++i) {
    if (!std::isfinite(bounds_mm[i])) {
      throw core::InvalidArgument("BoundingBox '" + box_id + "': bounds_mm[" + std::to_string(i) +
                                  "] is not finite");
    }
  }
  for (int a = 0; a < 3; ++a) {
    if (!(bounds_mm[2 * a + 1] > bounds_mm[2 * a])) {
      std::ostringstream s;
      s << "BoundingBox '" << box_id << "': bounds_mm " << kAxisNames[a] << "e ("
        << bounds_mm[2 * a + 1] << ") must be greater than " << kAxisNames[a] << "s ("
        << bounds_mm[2 * a] << ")";
      throw core::InvalidArgument(s.str());
    }
  }
  if (!T_image_box.allFinite()) {
    throw core::InvalidArgument("BoundingBox '" + box_id + "': T_image_box is not finite");
  }
  const Eigen::RowVector4d last_row = T_image_box.row(3);
  if (!(last_row - Eigen::RowVector4d(0, 0, 0, 1)).isZero(1e-12)) {
    std::ostringstream s;
    s << "BoundingBox '" << box_id << "': T_image_box last row must be [0, 0, 0, 1], got ["
      << last_row(0) << ", " << last_row(1) << ", " << last_row(2) << ", " << last_row(3) << "]";
    throw core::InvalidArgument(s.str());
  }
  const Eigen::Matrix3d A = T_image_box.block<3, 3>(0, 0);
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(A);
  const Eigen::Vector3d sv = svd.singularValues();
  if (!(sv(0) > 0.0) || sv(2) / sv(0) < 1e-9) {
    std::ostringstream s;
    s << "BoundingBox '" << box_id << "': T_image_box is singular (singular values " << sv(0)
      << ", " << sv(1) << ", " << sv(2) << ")";
    throw core::InvalidArgument(s.str());
  }
}

Eigen::Matrix4d BoundingBox::T_box_image() const {
  Eigen::Matrix4d inv = Eigen::Matrix4d::Identity();
  const Eigen::Matrix3d A_inv = T_image_box.block<3, 3>(0, 0).inverse();
  inv.block<3, 3>(0, 0) = A_inv;
  inv.block<3, 1>(0, 3) = -A_inv * T_image_box.block<3, 1>(0, 3);
  return inv;
}

bool BoundingBox::contains(const Eigen::Vector3d& p_image_mm) const {
  const Eigen::Matrix4d inv = T_box_image();
  const Eigen::Vector3d q = inv.block<3, 3>(0, 0) * p_image_mm + inv.block<3, 1>(0, 3);
  return within(bounds_mm, q);
}

Eigen::Vector3d BoundingBox::z_axis_image() const {
  return T_image_box.block<3, 1>(0, 2).normalized();
}

std::array<Eigen::Vector3d, 8> BoundingBox::corners_image_mm() const {
  std::array<Eigen::Vector3d, 8> out;
  for (int c = 0; c < 8; ++c) {
    const Eigen::Vector4d q(bounds_mm[c & 1], bounds_mm[2 + ((c >> 1) & 1)],
                            bounds_mm[4 + ((c >> 2) & 1)], 1.0);
    out[c] = (T_image_box * q).head<3>();
  }
  return out;
}

BoxMembership::BoxMembership(const BoundingBox& box) : bounds_mm_(box.bounds_mm) {
  box.validate();
  const Eigen::Matrix4d inv = box.T_box_image();
  A_box_image_ = inv.block<3, 3>(0, 0);
  t_box_image_ = inv.block<3, 1>(0, 3);
}

Eigen::Vector3d BoxMembership::to_box(const Eigen::Vector3d& p_image_mm) const {
  return A_box_image_ * p_image_mm + t_box_image_;
}

bool BoxMembership::contains(const Eigen::Vector3d& p_image_mm) const {
  return within(bounds_mm_, to_box(p_image_mm));
}

std::string box_to_json(const BoundingBox& box) {
  nlohmann::json j;
  j["box_id"] = box.box_id;
  j["bounds_mm"] = box.bounds_mm;
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 4; ++r) {
    rows.push_back({box.T_image_box(r, 0), box.T_image_box(r, 1), box.T_image_box(r, 2),
                    box.T_image_box(r, 3)});
  }
  j["T_image_box"] = rows;
  return j.dump(2) + "\n";
}

BoundingBox box_from_json(const std::string& json_text, const std::string& source) {
  const std::string where = "box JSON " + source + ": ";
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(json_text);
  } catch (const nlohmann::json::exception&
               e) {  // parse_error, and out_of_range for a number beyond double
    throw core::InvalidArgument(where + "not valid JSON (" + e.what() + ")");
  }
  if (!j.is_object()) {
    throw core::InvalidArgument(where + "top level must be an object");
  }
  BoundingBox box;
  if (!j.contains("box_id") || !j["box_id"].is_string()) {
    throw core::InvalidArgument(where + "field 'box_id' missing or not a string");
  }
  box.box_id = j["box_id"].get<std::string>();
  if (!j.contains("bounds_mm") || !j["bounds_mm"].is_array() || j["bounds_mm"].size() != 6) {
    throw core::InvalidArgument(where +
                                "field 'bounds_mm' must be an array of 6 numbers "
                                "[xs, xe, ys, ye, zs, ze]");
  }
  for (std::size_t i = 0; i < 6; ++i) {
    if (!j["bounds_mm"][i].is_number()) {
      throw core::InvalidArgument(where + "field 'bounds_mm'[" + std::to_string(i) +
                                  "] is not a number");
    }
    box.bounds_mm[i] = j["bounds_mm"][i].get<double>();
  }
  const auto& t = j.contains("T_image_box") ? j["T_image_box"] : nlohmann::json();
  if (!t.is_array() || t.size() != 4) {
    throw core::InvalidArgument(where + "field 'T_image_box' must be a 4x4 array of rows");
  }
  for (std::size_t r = 0; r < 4; ++r) {
    if (!t[r].is_array() || t[r].size() != 4) {
      throw core::InvalidArgument(where + "field 'T_image_box' row " + std::to_string(r) +
                                  " must be an array of 4 numbers");
    }
    for (std::size_t c = 0; c < 4; ++c) {
      if (!t[r][c].is_number()) {
        throw core::InvalidArgument(where + "field 'T_image_box'[" + std::to_string(r) + "][" +
                                    std::to_string(c) + "] is not a number");
      }
      box.T_image_box(static_cast<int>(r), static_cast<int>(c)) = t[r][c].get<double>();
    }
  }
  try {
    box.validate();
  } catch (const core::InvalidArgument& e) {
    throw core::InvalidArgument(where + e.what());
  }
  return box;
}

void save_box_json(const BoundingBox& box, const std::string& path) {
  box.validate();
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) {
    throw std::runtime_error("cannot write box JSON '" + path + "'");
  }
  out << box_to_json(box);
  if (!out) {
    throw std::runtime_error("error while writing box JSON '" + path + "'");
  }
}

BoundingBox load_box_json(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw std::runtime_error("cannot read box JSON '" + path + "' (missing or unreadable)");
  }
  std::ostringstream text;
  text << in.rdbuf();
  return box_from_json(text.str(), "'" + path + "'");
}

}  // namespace lamina::imaging
