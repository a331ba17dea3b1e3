#include "sim_world.hpp"

#include <algorithm>
#include <chrono>
#include <fstream>
#include <vector>

#include <nlohmann/json.hpp>

#include "lamina/core/clock.hpp"
#include "lamina/core/errors.hpp"
#include "lamina/registration/chain.hpp"
#include "lamina/ur5/comm/stream_framer.hpp"
#include "lamina/ur5/comm/tcp.hpp"
#include "lamina/ur5/rt/rt_packet.hpp"
#include "ur5_kinematics.hpp"

namespace lamina::verbs {

namespace {

// The burr moving less than this since the last anchor counts as standing still.
constexpr double kStillMm = 0.05;
// Farther than this from where the arm stood at first: "away from home" (BurrView).
constexpr double kAwayFromHomeMm = 20.0;

}  // namespace

SimWorld load_sim_world(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw core::Error("world: cannot open '" + path + "'");
  nlohmann::json j;
  try {
    in >> j;
  } catch (const std::exception& e) {
    throw core::Error("world '" + path + "': not JSON (" + e.what() + ")");
  }
  auto bad = [&](const std::string& field, const std::string& why) {
    return core::Error("world '" + path + "': " + field + " " + why);
  };
  SimWorld w;
  // `object[field]` as a rigid transform; `where` names the object in errors ("" at the top).
  auto rigid = [&](const nlohmann::json& object, const std::string& field,
                   const std::string& where) {
    const std::string name = where.empty() ? field : where + "." + field;
    if (!object.contains(field) || !object[field].is_array() || object[field].size() != 4)
      throw bad(name, "must be 4 rows of 4 numbers (mm)");
    Eigen::Matrix4d M;
    for (int r = 0; r < 4; ++r) {
      const auto& row = object[field][static_cast<std::size_t>(r)];
      if (!row.is_array() || row.size() != 4) throw bad(name, "must be 4 rows of 4 numbers");
      for (int c = 0; c < 4; ++c) {
        if (!row[static_cast<std::size_t>(c)].is_number())
          throw bad(name, "must hold numbers only");
        M(r, c) = row[static_cast<std::size_t>(c)].get<double>();
      }
    }
    try {
      return registration::checked_rigid(M, name);
    } catch (const std::exception& e) {
      throw bad(name, std::string("is not a rigid transform: ") + e.what());
    }
  };
  w.T_camera_robot = rigid(j, "T_camera_robot", "");
  w.T_camera_image = rigid(j, "T_camera_image", "");
  if (!j.contains("bit") || !j["bit"].is_object()) throw bad("bit", "must be an object");
  const auto& bit = j["bit"];
  if (!bit.contains("ball_centre_flange_mm") || !bit["ball_centre_flange_mm"].is_array() ||
      bit["ball_centre_flange_mm"].size() != 3)
    throw bad("bit.ball_centre_flange_mm", "must be [x, y, z] in mm");
  for (int k = 0; k < 3; ++k) {
    const auto& v = bit["ball_centre_flange_mm"][static_cast<std::size_t>(k)];
    if (!v.is_number()) throw bad("bit.ball_centre_flange_mm", "must hold numbers");
    w.ball_centre_flange_mm[k] = v.get<double>();
  }
  if (!bit.contains("radius_mm") || !bit["radius_mm"].is_number() ||
      !(bit["radius_mm"].get<double>() > 0 && bit["radius_mm"].get<double>() < 20))
    throw bad("bit.radius_mm", "must be a number in (0, 20) mm");
  w.burr_radius_mm = bit["radius_mm"].get<double>();
  if (j.contains("markers")) {
    if (!j["markers"].is_array()) throw bad("markers", "must be a list");
    for (std::size_t k = 0; k < j["markers"].size(); ++k) {
      const auto& jm = j["markers"][k];
      const std::string where = "markers[" + std::to_string(k) + "]";
      if (!jm.is_object() || !jm.contains("tool_id") || !jm["tool_id"].is_string())
        throw bad(where, "must be an object with a tool_id");
      WorldMarker m;
      m.tool_id = jm["tool_id"].get<std::string>();
      const bool on_patient = jm.contains("T_image_marker");
      const bool on_robot = jm.contains("T_robot_marker");
      if (on_patient == on_robot)
        throw bad(where, "(" + m.tool_id +
                             ") must have one of T_image_marker (on the patient) or "
                             "T_robot_marker (on the robot's base)");
      m.body = on_patient ? WorldMarker::Body::Patient : WorldMarker::Body::Robot;
      m.T_body_marker = rigid(jm, on_patient ? "T_image_marker" : "T_robot_marker", where);
      for (const auto& other : w.markers)
        if (other.tool_id == m.tool_id) throw bad(where, "places " + m.tool_id + " twice");
      w.markers.push_back(m);
    }
  }
  if (j.contains("probe_divot_camera_mm")) {
    const auto& d = j["probe_divot_camera_mm"];
    if (!d.is_array() || d.size() != 3 || !d[0].is_number() || !d[1].is_number() ||
        !d[2].is_number())
      throw bad("probe_divot_camera_mm", "must be [x, y, z] in mm");
    w.probe_divot_camera_mm =
        Eigen::Vector3d(d[0].get<double>(), d[1].get<double>(), d[2].get<double>());
  }
  return w;
}

void place_in_world(const SimWorld& world, sim::ndi::Scene& scene) {
  using Motion = sim::ndi::SceneTool::Motion;
  for (const auto& m : world.markers) {
    auto it = std::find_if(scene.tools.begin(), scene.tools.end(),
                           [&](const auto& t) { return t.tool_id == m.tool_id; });
    if (it == scene.tools.end())
      throw core::Error("world marker " + m.tool_id + ": the NDI scene tracks no tool " +
                        m.tool_id + " (add {\"tool_id\": \"" + m.tool_id + "\"} to its tools)");
    if (it->placed)
      throw core::Error("tool " + m.tool_id +
                        ": placed by both the NDI scene and the world (keep one)");
    const bool robot = m.body == WorldMarker::Body::Robot;
    if (it->motion != (robot ? Motion::RobotMounted : Motion::Static))
      throw core::Error("tool " + m.tool_id + ": the world fixes it on the " +
                        (robot ? "robot's base: its scene motion must be robot_mounted"
                               : "patient: its scene motion must be static"));
    // robot_mounted tools keep their pose in R (the device puts them in the camera frame).
    const Eigen::Isometry3d T = robot ? m.T_body_marker : world.T_camera_image * m.T_body_marker;
    it->position_mm = T.translation();
    it->orientation = Eigen::Quaterniond(T.linear()).normalized();
    it->placed = true;
  }
  if (!world.probe_divot_camera_mm) return;
  for (auto& t : scene.tools)
    if (!t.placed && (t.motion == Motion::Pivot || t.motion == Motion::TouchBurr)) {
      t.pivot_mm = *world.probe_divot_camera_mm;
      t.placed = true;
    }
}

void require_placed(const sim::ndi::Scene& scene) {
  for (const auto& t : scene.tools)
    if (!t.placed)
      throw core::Error("tool " + t.tool_id +
                        " has no pose: give it position_mm (or pivot_mm) in the NDI scene, or "
                        "place it in the world file (--world: markers, probe_divot_camera_mm)");
}

RobotInView::RobotInView(SimWorld world, std::string host, std::uint16_t port)
    : world_(std::move(world)), host_(std::move(host)), port_(port) {
  thread_ = std::thread([this] { run(); });
}

RobotInView::~RobotInView() {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
}

std::optional<sim::ndi::BurrView> RobotInView::view() const {
  std::lock_guard<std::mutex> lock(m_);
  const std::int64_t now = core::monotonic_ns();
  if (last_ns_ == 0 || now - last_ns_ > 500000000) return std::nullopt;
  sim::ndi::BurrView v;
  v.centre_camera_mm = world_.T_camera_robot * centre_robot_mm_;
  v.axis_camera = world_.T_camera_robot.linear() * axis_robot_;
  v.radius_mm = world_.burr_radius_mm;
  v.still_s = 1e-9 * static_cast<double>(now - anchor_ns_);
  v.away_from_home =
      home_robot_mm_ && (centre_robot_mm_ - *home_robot_mm_).norm() > kAwayFromHomeMm;
  return v;
}

void RobotInView::run() {
  using namespace std::chrono_literals;
  std::vector<std::uint8_t> buffer(8192);
  while (!stop_) {
    ur5::comm::TcpConnection c;
    try {
      c = ur5::comm::TcpConnection::connect(host_, port_, 500ms);
    } catch (const std::exception&) {
      std::this_thread::sleep_for(200ms);  // the arm's controller not up yet
      continue;
    }
    ur5::comm::StreamFramer framer(ur5::rt::kKnownSizes.front(), ur5::rt::kMaxPlausibleSize);
    while (!stop_) {
      const long n = c.receive_some(buffer.data(), buffer.size(), 100ms);
      if (n < 0) break;
      if (n == 0) continue;
      framer.feed(buffer.data(), static_cast<std::size_t>(n));
      const std::uint8_t* msg = nullptr;
      std::size_t size = 0;
      while (framer.next(msg, size)) {
        ur5::rt::RtState st;
        if (ur5::rt::decode(msg, size, st) != ur5::rt::DecodeError::kNone) {
          framer.reject_last();
          continue;
        }
        framer.accept_last();
        // The arm as it is (its joints), not as a program's TCP says: the bit's true offset.
        const Eigen::Isometry3d flange = sim::ur5::forward_kinematics(st.q_actual_rad);
        Eigen::Isometry3d flange_mm = flange;
        flange_mm.translation() *= 1000.0;
        const Eigen::Vector3d centre = flange_mm * world_.ball_centre_flange_mm;
        const std::int64_t now = core::monotonic_ns();
        std::lock_guard<std::mutex> lock(m_);
        if (!home_robot_mm_) home_robot_mm_ = centre;
        if (!anchor_robot_mm_ || (centre - *anchor_robot_mm_).norm() > kStillMm) {
          anchor_robot_mm_ = centre;
          anchor_ns_ = now;
        }
        centre_robot_mm_ = centre;
        axis_robot_ = flange.linear().col(2);
        last_ns_ = now;
        ++packets_;
      }
    }
  }
}

}  // namespace lamina::verbs
