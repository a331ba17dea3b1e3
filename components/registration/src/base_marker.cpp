#include "lamina/registration/base_marker.hpp"

#include <cstdio>
#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "lamina/core/errors.hpp"
#include "lamina/registration/chain.hpp"

namespace lamina::registration {

BaseMarkerRecord load_base_marker(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw core::Error("base marker record '" + path + "': cannot open it");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const std::exception& e) {
    throw core::Error("base marker record '" + path + "': not JSON (" + e.what() + ")");
  }
  auto bad = [&](const std::string& field, const std::string& why) {
    return core::Error("base marker record '" + path + "': " + field + " " + why);
  };
  BaseMarkerRecord r;
  try {
    if (!j.is_object()) throw bad("", "must be a JSON object");
    if (!j.contains("tool_id") || !j["tool_id"].is_string() ||
        j["tool_id"].get<std::string>().empty())
      throw bad("tool_id", "must be a non-empty string");
    r.tool_id = j["tool_id"].get<std::string>();
    if (!j.contains("T_robot_marker") || !j["T_robot_marker"].is_array() ||
        j["T_robot_marker"].size() != 4)
      throw bad("T_robot_marker", "must be 4 rows of 4 numbers (mm)");
    Eigen::Matrix4d M;
    for (int a = 0; a < 4; ++a) {
      const auto& row = j["T_robot_marker"][static_cast<std::size_t>(a)];
      if (!row.is_array() || row.size() != 4)
        throw bad("T_robot_marker", "must be 4 rows of 4 numbers");
      for (int b = 0; b < 4; ++b) {
        if (!row[static_cast<std::size_t>(b)].is_number())
          throw bad("T_robot_marker", "must hold numbers");
        M(a, b) = row[static_cast<std::size_t>(b)].get<double>();
      }
    }
    try {
      r.T_robot_marker = checked_rigid(M, "T_robot_marker");
    } catch (const std::exception& e) {
      throw bad("T_robot_marker", std::string("is not rigid: ") + e.what());
    }
    if (!j.contains("registered_unix_ns") || !j["registered_unix_ns"].is_number_integer() ||
        j["registered_unix_ns"].get<std::int64_t>() <= 0)
      throw bad("registered_unix_ns", "must be a positive integer (CLOCK_REALTIME ns)");
    r.registered_unix_ns = j["registered_unix_ns"].get<std::int64_t>();
    if (!j.contains("tre_tracker_robot_mm") || !j["tre_tracker_robot_mm"].is_number() ||
        !(j["tre_tracker_robot_mm"].get<double>() >= 0 &&
          j["tre_tracker_robot_mm"].get<double>() < 100))
      throw bad("tre_tracker_robot_mm", "must be a number in [0, 100) mm");
    r.tre_tracker_robot_mm = j["tre_tracker_robot_mm"].get<double>();
    r.source = j.value("source", "");
    if (j.contains("bit_ball_centre_flange_mm")) {
      const auto& b = j["bit_ball_centre_flange_mm"];
      if (!b.is_array() || b.size() != 3 || !b[0].is_number() || !b[1].is_number() ||
          !b[2].is_number())
        throw bad("bit_ball_centre_flange_mm", "must be [x, y, z] in mm");
      r.bit_ball_centre_flange_mm =
          Eigen::Vector3d(b[0].get<double>(), b[1].get<double>(), b[2].get<double>());
      if (!r.bit_ball_centre_flange_mm->allFinite() || r.bit_ball_centre_flange_mm->norm() > 1000)
        throw bad("bit_ball_centre_flange_mm", "must be finite and within 1 m of the flange");
      if (!j.contains("bit_sd_mm") || !j["bit_sd_mm"].is_number() ||
          !(j["bit_sd_mm"].get<double>() >= 0 && j["bit_sd_mm"].get<double>() < 100))
        throw bad("bit_sd_mm", "must be a number in [0, 100) mm with bit_ball_centre_flange_mm");
      r.bit_sd_mm = j["bit_sd_mm"].get<double>();
    }
  } catch (const nlohmann::json::exception& e) {
    throw bad("", e.what());
  }
  return r;
}

void save_base_marker(const std::string& path, const BaseMarkerRecord& r) {
  nlohmann::json rows = nlohmann::json::array();
  for (int a = 0; a < 4; ++a)
    rows.push_back({r.T_robot_marker(a, 0), r.T_robot_marker(a, 1), r.T_robot_marker(a, 2),
                    r.T_robot_marker(a, 3)});
  nlohmann::json j = {{"tool_id", r.tool_id},
                      {"T_robot_marker", rows},
                      {"registered_unix_ns", r.registered_unix_ns},
                      {"tre_tracker_robot_mm", r.tre_tracker_robot_mm},
                      {"source", r.source}};
  if (r.bit_ball_centre_flange_mm) {
    const auto& b = *r.bit_ball_centre_flange_mm;
    j["bit_ball_centre_flange_mm"] = {b.x(), b.y(), b.z()};
    j["bit_sd_mm"] = r.bit_sd_mm;
  }
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp);
    if (!out) throw core::RuntimeFailure("base marker record: cannot write '" + tmp + "'");
    out << j.dump(1) << "\n";
    if (!out) throw core::RuntimeFailure("base marker record: writing '" + tmp + "' failed");
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec)
    throw core::RuntimeFailure("base marker record: cannot rename to '" + path +
                               "': " + ec.message());
}

Eigen::Isometry3d tracker_robot_from_base_marker(const BaseMarkerRecord& record,
                                                 const Eigen::Isometry3d& T_N_marker) {
  return record.T_robot_marker * T_N_marker.inverse();
}

Eigen::Isometry3d mean_pose(const std::vector<Eigen::Isometry3d>& poses) {
  if (poses.empty()) throw core::InvalidArgument("mean_pose of no poses");
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  Eigen::Vector4d q_sum = Eigen::Vector4d::Zero();
  const Eigen::Quaterniond first(poses.front().linear());
  for (const auto& p : poses) {
    t += p.translation();
    Eigen::Quaterniond q(p.linear());
    if (q.dot(first) < 0) q.coeffs() *= -1;
    q_sum += q.coeffs();
  }
  Eigen::Isometry3d out = Eigen::Isometry3d::Identity();
  out.translation() = t / static_cast<double>(poses.size());
  Eigen::Quaterniond q;
  q.coeffs() = q_sum.normalized();
  out.linear() = q.toRotationMatrix();
  return out;
}

double disagreement_at_mm(const Eigen::Isometry3d& a, const Eigen::Isometry3d& b,
                          const Eigen::Vector3d& p) {
  return (a * p - b * p).norm();
}

}  // namespace lamina::registration
