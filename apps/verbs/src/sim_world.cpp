#include "sim_world.hpp"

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
  auto rigid = [&](const char* field) {
    if (!j.contains(field) || !j[field].is_array() || j[field].size() != 4)
      throw bad(field, "must be 4 rows of 4 numbers (mm)");
    Eigen::Matrix4d M;
    for (int r = 0; r < 4; ++r) {
      const auto& row = j[field][static_cast<std::size_t>(r)];
      if (!row.is_array() || row.size() != 4) throw bad(field, "must be 4 rows of 4 numbers");
      for (int c = 0; c < 4; ++c) {
        if (!row[static_cast<std::size_t>(c)].is_number())
          throw bad(field, "must hold numbers only");
        M(r, c) = row[static_cast<std::size_t>(c)].get<double>();
      }
    }
    try {
      return registration::checked_rigid(M, field);
    } catch (const std::exception& e) {
      throw bad(field, std::string("is not a rigid transform: ") + e.what());
    }
  };
  w.T_camera_robot = rigid("T_camera_robot");
  w.T_camera_image = rigid("T_camera_image");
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
  return w;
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
