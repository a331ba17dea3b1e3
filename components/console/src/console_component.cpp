// Glue of the console component: DDS samples <-> the browser's messages. Every callback of the
// web server is posted onto the component's own thread, so all state below is touched by that
// thread only; the server's send functions are thread-safe. Ports and parameters:
// lamina/console/console_component.hpp.
#include "lamina/console/console_component.hpp"

#include <deque>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
#include <optional>
#include <set>
#include <string>

#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "lamina/core/errors.hpp"
#include "commonPubSubTypes.h"
#include "imagingPubSubTypes.h"
#include "lamina/console/messages.hpp"
#include "lamina/console/slices.hpp"
#include "lamina/console/web_server.hpp"
#include "lamina/core/clock.hpp"
#include "lamina/core/component.hpp"
#include "lamina/imaging_dds/box_transport.hpp"
#include "lamina/imaging_dds/geometry.hpp"
#include "lamina/imaging_dds/volume_transport.hpp"
#include "planningPubSubTypes.h"
#include "registrationPubSubTypes.h"
#include "robotPubSubTypes.h"
#include "safetyPubSubTypes.h"
#include "trackerPubSubTypes.h"
#include "volumePubSubTypes.h"

namespace lamina::console {
namespace {

// Where the registration predicted its TRE: the `target=` entry of its inputs (the surgeon's
// box, the volume's centre, a parameter), "unknown" without one.
std::string tre_target(const std::string& inputs) {
  const auto at = inputs.find("target=");
  if (at == std::string::npos) return "unknown";
  const auto end = inputs.find(';', at);
  return inputs.substr(at + 7, end == std::string::npos ? std::string::npos : end - at - 7);
}

using nlohmann::json;
namespace fs = std::filesystem;

constexpr std::size_t kEventHistory = 200;

json row_major(const Eigen::Matrix4d& M) {
  json a = json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) a.push_back(M(r, c));
  return a;
}

json vec(const lamina::Vector3& v) { return json::array({v.x(), v.y(), v.z()}); }

const char* motion_state_name(lamina::MotionState s) {
  switch (s) {
    case lamina::MOTION_IDLE:
      return "idle";
    case lamina::MOTION_RUNNING:
      return "running";
    case lamina::MOTION_COMPLETED:
      return "completed";
    case lamina::MOTION_STOPPED:
      return "stopped";
    case lamina::MOTION_FAULT:
      return "fault";
  }
  return "?";
}

const char* lifecycle_name(lamina::LifecycleState s) {
  switch (s) {
    case lamina::LIFECYCLE_CONSTRUCTED:
      return "constructed";
    case lamina::LIFECYCLE_CONFIGURED:
      return "configured";
    case lamina::LIFECYCLE_RUNNING:
      return "running";
    case lamina::LIFECYCLE_STOPPED:
      return "stopped";
    case lamina::LIFECYCLE_FAULT:
      return "fault";
  }
  return "?";
}

const char* tool_status_name(lamina::ToolStatus s) {
  switch (s) {
    case lamina::TOOL_VALID:
      return "valid";
    case lamina::TOOL_MISSING:
      return "missing";
    case lamina::TOOL_DISABLED:
      return "disabled";
    case lamina::TOOL_OUT_OF_VOLUME:
      return "out_of_volume";
    case lamina::TOOL_PARTIALLY_OUT_OF_VOLUME:
      return "partially_out_of_volume";
  }
  return "?";
}

class ConsoleComponent : public core::Component {
 public:
  explicit ConsoleComponent(core::ComponentContext ctx) : Component(std::move(ctx)) {
    slices_ = params().get<bool>("slices", true);
    box_out_ = &declare_output<lamina::BoundingBoxPubSubType>("lamina/roi/box", "command");
    stop_out_ = &declare_output<lamina::StopCommandPubSubType>("lamina/safety/stop", "safety");
    command_out_ =
        &declare_output<lamina::OperatorCommandPubSubType>("lamina/operator/command", "command");

    declare_input<lamina::BoundingBoxPubSubType>(
        "lamina/roi/box", "command",
        [this](const lamina::BoundingBox& b, const core::SampleMeta&) { on_box(b); });
    declare_input<lamina::SurfaceMeshPubSubType>(
        "lamina/roi/mesh", "latched",
        [this](const lamina::SurfaceMesh& m, const core::SampleMeta&) { on_mesh(m); });
    declare_input<lamina::SurfacePairsPubSubType>(
        "lamina/sampler/pairs", "latched",
        [this](const lamina::SurfacePairs& p, const core::SampleMeta&) { on_pairs(p); });
    declare_input<lamina::GrindingPathPubSubType>(
        "lamina/planner/path", "latched",
        [this](const lamina::GrindingPath& p, const core::SampleMeta&) { on_path(p); });
    declare_input<lamina::RegistrationPubSubType>(
        "lamina/registration/result", "latched",
        [this](const lamina::Registration& r, const core::SampleMeta&) { on_registration(r); });
    declare_input<lamina::ToolCalibrationPubSubType>(
        "lamina/registration/tool_calibration", "latched",
        [this](const lamina::ToolCalibration& c, const core::SampleMeta&) { on_calibration(c); });
    if (slices_) {
      declare_input<lamina::VolumeInfoPubSubType>(
          "lamina/volume/info", "latched",
          [this](const lamina::VolumeInfo& i, const core::SampleMeta&) {
            if (!assembler_.on_info(i)) log().error("{}", assembler_.error());
            check_volume();
          });
      declare_input<lamina::VolumeChunkPubSubType>(
          "lamina/volume/chunks", "bulk",
          [this](const lamina::VolumeChunk& c, const core::SampleMeta&) {
            if (!assembler_.on_chunk(c)) log().error("{}", assembler_.error());
            check_volume();
          });
    }
    // A reader's deadline must be at least the writer's offer or DDS does not match them; the
    // console only displays, so it asks for none worth mentioning.
    core::QosOverrides relaxed;
    relaxed.deadline = std::chrono::seconds(3600);
    declare_input<lamina::RobotStatePubSubType>(
        "lamina/robot/state", "telemetry",
        [this](const lamina::RobotState& s, const core::SampleMeta&) { on_robot(s); }, relaxed);
    declare_input<lamina::ToolPosePubSubType>(
        "lamina/tracker/tool_pose", "telemetry",
        [this](const lamina::ToolPose& p, const core::SampleMeta&) { on_tool(p); }, relaxed);
    declare_input<lamina::MotionStatusPubSubType>(
        "lamina/robot/motion_status", "latched",
        [this](const lamina::MotionStatus& s, const core::SampleMeta&) { on_motion(s); });
    declare_input<lamina::StopCommandPubSubType>(
        "lamina/safety/stop", "safety",
        [this](const lamina::StopCommand& s, const core::SampleMeta&) { on_stop_seen(s); });
    declare_input<lamina::SafetyEventPubSubType>(
        "lamina/safety/event", "safety",
        [this](const lamina::SafetyEvent& e, const core::SampleMeta&) { on_event(e); });
    declare_input<lamina::SafetyStatusPubSubType>(
        "lamina/safety/status", "heartbeat",
        [this](const lamina::SafetyStatus& s, const core::SampleMeta&) { on_safety_status(s); });
    declare_input<lamina::HeartbeatPubSubType>(
        "lamina/system/heartbeat", "heartbeat",
        [this](const lamina::Heartbeat& h, const core::SampleMeta&) { on_heartbeat(h); });
  }

 protected:
  void on_configure() override {
    WebServerOptions o;
    o.bind = params().get<std::string>("bind", "127.0.0.1");
    o.port = static_cast<std::uint16_t>(params().get_int("port", 0, 0, 65535));
    const auto root = params().get<std::string>("web_root", LAMINA_CONSOLE_WEB_DIR);
    telemetry_period_ns_ =
        static_cast<std::int64_t>(1e9 / params().get_double("telemetry_hz", 20.0, 0.5, 500.0));
    operator_id_ = params().get<std::string>("operator_id", "console");
    if (operator_id_.empty() || operator_id_.size() > 63)
      params().fail("operator_id", "must be 1 to 63 characters");
    url_file_ = params().get<std::string>("url_file", "");
    const auto box_file = params().get<std::string>("box_file", "");
    if (!box_file.empty()) {
      try {
        box_ = imaging::load_box_json(box_file);
      } catch (const std::exception& e) {
        params().fail("box_file", e.what());
      }
      box_source_ = "file";
    }
    if (!fs::is_directory(fs::path(root) / "app"))
      params().fail("web_root", "'" + root + "' has no app/ folder");
    o.mounts.push_back({"/", (fs::path(root) / "app").string()});
    const fs::path three = fs::path(root) / "node_modules" / "three";
    if (fs::is_directory(three)) {
      o.mounts.push_back({"/vendor/three/", three.string()});
    } else {
      // The bench still runs; the page says what is missing.
      log().warn(
          "{} is missing: run scripts/setup (npm ci in {}); the page cannot draw without three.js",
          three.string(), root);
    }
    WebServer::Handlers h;
    h.on_open = [this](WebServer::ClientId id) { post([this, id] { on_client(id); }); };
    h.on_text = [this](WebServer::ClientId id, const std::string& text) {
      post([this, id, text] { on_message(id, text); });
    };
    h.on_close = [this](WebServer::ClientId id) {
      post([this, id] { log().info("browser {} left", id); });
    };
    try {
      server_ = std::make_unique<WebServer>(o, std::move(h));
    } catch (const std::exception& e) {
      const std::string why = e.what();
      params().fail(why.find("bad bind address") != std::string::npos ? "bind" : "port", why);
    }
  }

  void on_start() override {
    server_->start();
    // One plain line that scripts and tests can read, beside the log.
    std::cout << "console: " << server_->url() << std::endl;
    if (!url_file_.empty()) {
      std::ofstream(url_file_) << server_->url() << "\n";
      if (!std::ifstream(url_file_)) log().error("cannot write the URL to {}", url_file_);
    }
    log().info("serving the console at {}", server_->url());
    add_timer(std::chrono::nanoseconds(telemetry_period_ns_), [this] { flush_telemetry(); });
  }

  void on_stop() noexcept override {
    if (server_) server_->stop();
  }

 private:
  // ---- browser -> DDS ------------------------------------------------------------------
  void on_client(WebServer::ClientId id) {
    log().info("browser {} connected", id);
    server_->send_text(id, json{{"type", "hello"},
                                {"component", name()},
                                {"client", id},
                                {"slices", slices_},
                                {"three", true}}
                               .dump());
    // The box before the volume: the page then opens the slices through the box's centre.
    if (box_)
      server_->send_text(id,
                         box_json(*box_, box_revision_shown_, box_volume_id_, box_source_).dump());
    if (volume_json_) server_->send_text(id, volume_json_->dump());
    for (const auto* f : {&mesh_frame_, &pairs_frame_, &path_frame_}) {
      if (*f) server_->send_binary(id, *f);
    }
    for (const auto* j :
         {&tour_json_, &approach_json_, &registration_json_, &motion_json_, &robot_json_}) {
      if (*j) server_->send_text(id, (*j)->dump());
    }
    for (const auto& [tool, c] : calibrations_) server_->send_text(id, c.dump());
    for (const auto& [n, s] : safety_status_) server_->send_text(id, s.dump());
    for (const auto& [n, h] : heartbeats_) server_->send_text(id, h.dump());
    for (const auto& e : events_) server_->send_text(id, e.dump());
  }

  void on_message(WebServer::ClientId id, const std::string& text) {
    auto parsed = parse_client_message(text);
    if (auto* err = std::get_if<ParseError>(&parsed)) {
      log().warn("browser {}: {}", id, err->message);
      server_->send_text(id, error_message(err->message));
      return;
    }
    std::visit([&](const auto& m) { handle(id, m); }, std::get<ClientMessage>(parsed));
  }

  void handle(WebServer::ClientId id, const BoxEdit& edit) {
    const std::uint32_t revision = ++box_revision_;
    auto sample = imaging::box_to_idl(edit.box, revision, box_volume_id_);
    if (!box_out_->publish(sample)) {
      server_->send_text(
          id, error_message("box revision " + std::to_string(revision) + " could not be written",
                            "box"));
      return;
    }
    own_revisions_.insert(revision);
    if (own_revisions_.size() > 1024) own_revisions_.erase(own_revisions_.begin());
    box_ = edit.box;
    box_revision_shown_ = revision;
    box_source_ = name();
    server_->send_text(id, json{{"type", "box_ack"},
                                {"edit_id", edit.edit_id},
                                {"revision", revision},
                                {"readers", box_out_->matched_readers()}}
                               .dump());
    server_->broadcast_text(box_json(*box_, revision, box_volume_id_, box_source_).dump());
  }

  void handle(WebServer::ClientId id, const SliceRequest& r) {
    if (!volume_) {
      server_->send_text(id, error_message(slices_ ? "no volume received yet"
                                                   : "slices are off (parameter slices=false)",
                                           "slice"));
      return;
    }
    try {
      server_->send_binary(id, std::make_shared<const std::string>(encode_slice(
                                   extract_slice(*volume_, r.axis, r.index), volume_id_)));
    } catch (const core::InvalidArgument& e) {
      server_->send_text(id, error_message(e.what(), "slice"));
    }
  }

  void handle(WebServer::ClientId id, const StopRequest&) {
    lamina::StopCommand stop;
    stop.channel("operator");
    stop.header().stamp_ns(core::realtime_ns());
    const std::string cid = "console-stop-" + std::to_string(core::realtime_ns());
    stop.command_id(cid);
    stop.kind(lamina::STOP_MOTION);
    stop.rule("operator");
    stop.reason("stop button on the console (" + operator_id_ + ")");
    const bool ok = stop_out_->publish(stop);
    log().warn("STOP pressed in browser {}: {}", id, ok ? "sent" : "NOT SENT");
    server_->broadcast_text(json{{"type", "stop_ack"},
                                 {"command_id", cid},
                                 {"sent", ok},
                                 {"readers", stop_out_->matched_readers()}}
                                .dump());
    if (!ok) server_->send_text(id, error_message("the StopCommand could not be written", "stop"));
  }

  void handle(WebServer::ClientId id, const RearmRequest&) {
    send_command(id, lamina::OPERATOR_REARM, "", "rearm");
  }

  void handle(WebServer::ClientId id, const ExecuteRequest& r) {
    // The robot registration's latest tour and the offset correction's latest approach run like
    // a plan (the monitors check them).
    const bool tour = (tour_json_ && (*tour_json_)["plan_hash"] == r.plan_hash) ||
                      (approach_json_ && (*approach_json_)["plan_hash"] == r.plan_hash);
    if (!tour && (!path_summary_ || !(*path_summary_)["verified"].get<bool>() ||
                  (*path_summary_)["plan_hash"] != r.plan_hash)) {
      server_->send_text(
          id,
          error_message("plan '" + r.plan_hash + "' is not the latest verified plan", "execute"));
      return;
    }
    send_command(id, lamina::OPERATOR_EXECUTE, r.plan_hash, "execute");
  }

  // The registration component collects the tool's poses for duration_s and answers on
  // lamina/registration/tool_calibration (shown by on_calibration).
  void handle(WebServer::ClientId id, const CalibrateRequest& r) {
    send_command(id, lamina::OPERATOR_CALIBRATE_TOOL, "", "calibrate",
                 [&](lamina::OperatorCommand& cmd) {
                   cmd.tool_id(r.tool_id);
                   cmd.duration_s(r.duration_s);
                 });
  }

  // The planner answers with the tour (shown by on_path), the registration component with the
  // Registration (shown by on_registration) once the surgeon has run the tour.
  void handle(WebServer::ClientId id, const RegisterRobotRequest& r) {
    send_command(id, lamina::OPERATOR_REGISTER_ROBOT, "", "register_robot",
                 [&](lamina::OperatorCommand& cmd) { cmd.duration_s(r.duration_s); });
  }

  // The planner answers with the approach (shown by on_path), the registration component with
  // the corrected Registration (or its withdrawal) once the surgeon has run it.
  void handle(WebServer::ClientId id, const CorrectOffsetRequest&) {
    send_command(id, lamina::OPERATOR_CORRECT_OFFSET, "", "correct_offset");
  }

  // The adapter sets the controller's speed slider and answers on motion_status; the robot
  // state shows the fraction the controller applies (target_speed_fraction).
  void handle(WebServer::ClientId id, const SpeedOverrideRequest& r) {
    send_command(id, lamina::OPERATOR_SET_SPEED_SLIDER, "", "speed_override",
                 [&](lamina::OperatorCommand& cmd) { cmd.speed_fraction(r.fraction); });
  }

  void send_command(WebServer::ClientId id, lamina::OperatorAction action,
                    const std::string& plan_hash, const std::string& what,
                    const std::function<void(lamina::OperatorCommand&)>& fill = {}) {
    lamina::OperatorCommand cmd;
    cmd.header().stamp_ns(core::realtime_ns());
    const std::string cid = "console-" + what + "-" + std::to_string(core::realtime_ns());
    cmd.command_id(cid);
    cmd.action(action);
    cmd.plan_hash(plan_hash);
    if (fill) fill(cmd);
    cmd.operator_id(operator_id_);
    const bool ok = command_out_->publish(cmd);
    log().info("{} from browser {}: {}", what, id, ok ? "sent" : "NOT SENT");
    server_->broadcast_text(json{{"type", "command_ack"},
                                 {"command", what},
                                 {"command_id", cid},
                                 {"sent", ok},
                                 {"readers", command_out_->matched_readers()}}
                                .dump());
  }

  // ---- DDS -> browser ------------------------------------------------------------------
  void check_volume() {
    if (assembler_.state() != imaging::VolumeAssembler::State::Complete) return;
    volume_id_ = assembler_.info()->volume_id().to_string();
    const lamina::VolumeInfo info = *assembler_.info();
    volume_ = assembler_.take_volume();
    const Eigen::Matrix4d T = volume_->T_image_voxel();
    const auto& d = volume_->dims();
    volume_json_ =
        json{{"type", "volume"},
             {"volume_id", volume_id_},
             {"dims", {d[0], d[1], d[2]}},
             {"spacing_mm",
              {volume_->spacing_mm()[0], volume_->spacing_mm()[1], volume_->spacing_mm()[2]}},
             {"T_image_voxel", row_major(T)},
             {"T_voxel_image", row_major(T.inverse())},
             {"intensity_min", info.intensity_min()},
             {"intensity_max", info.intensity_max()},
             {"modality", info.modality().to_string()}};
    log().info("volume '{}' received for the slices", volume_id_);
    server_->broadcast_text(volume_json_->dump());
  }

  void on_box(const lamina::BoundingBox& sample) {
    const std::string source = sample.header().source().to_string();
    box_revision_ = std::max(box_revision_, sample.revision());
    // Our own edit comes back through our reader: already shown. (The source alone does not
    // tell: `lamina operator` writes as its operator id, "console" by default.)
    if (source == name() && own_revisions_.count(sample.revision())) return;
    imaging::BoundingBox b = imaging::box_from_idl(sample);
    try {
      b.validate();
    } catch (const core::InvalidArgument& e) {
      log().warn("box revision {} from '{}' not shown: {}", sample.revision(), source, e.what());
      return;
    }
    box_ = b;
    box_revision_shown_ = sample.revision();
    box_volume_id_ = sample.volume_id().to_string();
    box_source_ = source;
    server_->broadcast_text(
        box_json(*box_, box_revision_shown_, box_volume_id_, box_source_).dump());
  }

  void on_mesh(const lamina::SurfaceMesh& m) {
    json h = {{"kind", "mesh"},
              {"volume_id", m.volume_id().to_string()},
              {"box_id", m.box_id().to_string()},
              {"box_revision", m.box_revision()},
              {"isovalue", m.isovalue()},
              {"compute_ms", m.compute_ms()},
              {"source", m.header().source().to_string()}};
    mesh_frame_ = std::make_shared<const std::string>(
        encode_frame(std::move(h),
                     {{"vertices", DType::kFloat32, m.vertices_mm().data(), m.vertices_mm().size()},
                      {"triangles", DType::kUint32, m.triangles().data(), m.triangles().size()}}));
    server_->broadcast_binary(mesh_frame_);
  }

  void on_pairs(const lamina::SurfacePairs& p) {
    std::vector<float> upper, lower;
    for (const auto& c : p.pairs()) {
      if (c.upper_hit())
        upper.insert(upper.end(),
                     {float(c.upper_mm().x()), float(c.upper_mm().y()), float(c.upper_mm().z())});
      if (c.lower_hit())
        lower.insert(lower.end(),
                     {float(c.lower_mm().x()), float(c.lower_mm().y()), float(c.lower_mm().z())});
    }
    json h = {{"kind", "pairs"},
              {"box_id", p.box_id().to_string()},
              {"box_revision", p.box_revision()},
              {"rows", p.rows()},
              {"cols", p.cols()},
              {"up_direction", vec(p.up_direction())},
              {"cells", p.pairs().size()}};
    pairs_frame_ = std::make_shared<const std::string>(
        encode_frame(std::move(h), {{"upper", DType::kFloat32, upper.data(), upper.size()},
                                    {"lower", DType::kFloat32, lower.data(), lower.size()}}));
    server_->broadcast_binary(pairs_frame_);
  }

  void on_path(const lamina::GrindingPath& p) {
    const auto& w = p.waypoints();
    if (p.purpose() == lamina::PATH_ROBOT_REGISTRATION) {
      // The robot registration's tour lives in frame R alone (no image position yet): shown in
      // the registration panel, never in place of the plan.
      json stations = json::array();
      for (const auto& wp : w)
        stations.push_back({wp.tip_robot_mm().x(), wp.tip_robot_mm().y(), wp.tip_robot_mm().z()});
      tour_json_ = json{{"type", "tour"},
                        {"plan_hash", p.plan_hash().to_string()},
                        {"stations_robot_mm", stations},
                        {"speed_mm_s", p.v_max_mm_s()},
                        {"dwell_s", p.dwell_s()}};
      server_->broadcast_text(tour_json_->dump());
      return;
    }
    if (p.purpose() == lamina::PATH_CONTACT_APPROACH) {
      // The offset correction's approach: a guarded move down the plan's start, shown in the
      // plan panel (its three points are not the plan).
      const auto e = p.contact_expected_robot_mm();
      approach_json_ = json{{"type", "approach"},
                            {"plan_hash", p.plan_hash().to_string()},
                            {"contact_expected_robot_mm", {e.x(), e.y(), e.z()}},
                            {"contact_force_n", p.contact_force_n()},
                            {"speed_mm_s", p.v_min_mm_s()}};
      server_->broadcast_text(approach_json_->dump());
      return;
    }
    std::vector<float> positions, speed;
    std::vector<std::uint32_t> layer;
    std::vector<std::uint8_t> kind;
    positions.reserve(3 * w.size());
    for (const auto& wp : w) {
      positions.insert(positions.end(), {float(wp.tip_image_mm().x()), float(wp.tip_image_mm().y()),
                                         float(wp.tip_image_mm().z())});
      speed.push_back(static_cast<float>(wp.speed_mm_s()));
      layer.push_back(wp.layer());
      kind.push_back(static_cast<std::uint8_t>(wp.kind()));
    }
    path_summary_ = json{{"plan_hash", p.plan_hash().to_string()},
                         {"verified", p.verified()},
                         {"box_id", p.box_id().to_string()},
                         {"registration_id", p.registration_id().to_string()},
                         {"layer_count", p.layer_count()},
                         {"waypoint_count", w.size()},
                         {"v_min_mm_s", p.v_min_mm_s()},
                         {"v_max_mm_s", p.v_max_mm_s()},
                         {"c_m", p.c_m()},
                         {"margin_mm", p.margin_mm()},
                         {"layer_thickness_mm", p.layer_thickness_mm()}};
    json h = *path_summary_;
    h["kind"] = "path";
    path_frame_ = std::make_shared<const std::string>(encode_frame(
        std::move(h), {{"positions", DType::kFloat32, positions.data(), positions.size()},
                       {"speed", DType::kFloat32, speed.data(), speed.size()},
                       {"layer", DType::kUint32, layer.data(), layer.size()},
                       {"kind", DType::kUint8, kind.data(), kind.size()}}));
    server_->broadcast_binary(path_frame_);
  }

  void on_registration(const lamina::Registration& r) {
    const Eigen::Matrix4d T_RI = imaging::transform_from_idl(r.T_robot_image());
    if (r.valid() && T_RI.allFinite() &&
        std::abs(T_RI.topLeftCorner<3, 3>().determinant()) > 1e-9) {
      T_image_robot_ = T_RI.inverse();
    } else {
      T_image_robot_.reset();
    }
    json residuals = json::array();
    for (double v : r.tracker_robot_residuals_mm()) residuals.push_back(v);
    registration_json_ = json{{"type", "registration"},
                              {"registration_id", r.registration_id().to_string()},
                              {"valid", r.valid()},
                              {"refusal", r.refusal().to_string()},
                              {"fre_image_tracker_mm", r.fre_image_tracker_mm()},
                              {"fre_tracker_robot_mm", r.fre_tracker_robot_mm()},
                              {"tracker_robot_method", r.tracker_robot_method().to_string()},
                              {"tracker_robot_residuals_mm", residuals},
                              {"tracker_robot_stamp_ns", r.tracker_robot_stamp_ns()},
                              {"tre_image_tracker_mm", r.tre_image_tracker_mm()},
                              {"tre_tracker_robot_mm", r.tre_tracker_robot_mm()},
                              {"predicted_tre_mm", r.predicted_tre_mm()},
                              {"fle_mm", r.fle_mm()},
                              {"offset_correction_mm", r.offset_correction_mm()},
                              {"target_image_mm", vec(r.target_image_mm())},
                              {"tre_target", tre_target(r.inputs().to_string())}};
    server_->broadcast_text(registration_json_->dump());
  }

  // One per tool, the latest attempt: accepted with its tip and residual, or refused and why.
  void on_calibration(const lamina::ToolCalibration& c) {
    const std::string tool = c.tool_id().to_string();
    json j = {{"type", "tool_calibration"},
              {"tool_id", tool},
              {"command_id", c.command_id().to_string()},
              {"accepted", c.accepted()},
              {"refusal", c.refusal().to_string()},
              {"reference_frame", c.reference_frame().to_string()},
              {"point", c.point().to_string()},
              {"method", c.method().to_string()},
              {"predicted_sd_mm", c.predicted_sd_mm()},
              {"residual_rms_mm", c.residual_rms_mm()},
              {"pose_count", c.pose_count()},
              {"poses_seen", c.poses_seen()},
              {"max_jaccard", c.max_jaccard()},
              {"min_pair_angle_deg", c.min_pair_angle_deg()}};
    const Eigen::Vector3d tip = imaging::vector_from_idl(c.t_tool_tip_mm());
    if (c.accepted() && tip.allFinite()) j["t_tool_tip_mm"] = {tip.x(), tip.y(), tip.z()};
    calibrations_[tool] = j;
    server_->broadcast_text(j.dump());
  }

  void on_robot(const lamina::RobotState& s) {
    const Eigen::Vector3d tcp_mm(1000.0 * s.tcp_position_m()[0], 1000.0 * s.tcp_position_m()[1],
                                 1000.0 * s.tcp_position_m()[2]);
    const Eigen::Vector3d f(s.tcp_force_n()[0], s.tcp_force_n()[1], s.tcp_force_n()[2]);
    const Eigen::Vector3d v(s.tcp_speed_m_s()[0], s.tcp_speed_m_s()[1], s.tcp_speed_m_s()[2]);
    json j = {{"type", "robot"},
              {"tcp_robot_mm", {tcp_mm.x(), tcp_mm.y(), tcp_mm.z()}},
              {"force_n", f.norm()},
              {"force_xyz_n", {f.x(), f.y(), f.z()}},
              {"speed_mm_s", 1000.0 * v.norm()},
              {"current_waypoint", s.current_waypoint()},
              {"program_running", s.program_running()},
              {"robot_mode", s.robot_mode()},
              {"safety_mode", s.safety_mode()},
              {"connected", s.connected()},
              {"speed_override", s.target_speed_fraction()},
              {"speed_scaling", s.speed_scaling()},
              {"stamp_ns", s.header().stamp_ns()}};
    if (T_image_robot_) {
      const Eigen::Vector3d tip = (*T_image_robot_ * tcp_mm.homogeneous()).head<3>();
      j["tip_image_mm"] = {tip.x(), tip.y(), tip.z()};
    }
    robot_json_ = std::move(j);
    robot_dirty_ = true;
  }

  void on_tool(const lamina::ToolPose& p) {
    tools_[p.tool_id().to_string()] = json{{"tool_id", p.tool_id().to_string()},
                                           {"status", tool_status_name(p.status())},
                                           {"rms_error_mm", p.rms_error_mm()},
                                           {"frame_number", p.frame_number()}};
    tools_dirty_ = true;
  }

  void flush_telemetry() {
    if (robot_dirty_ && robot_json_) server_->broadcast_text(robot_json_->dump(), true);
    robot_dirty_ = false;
    if (tools_dirty_) {
      json list = json::array();
      for (const auto& [id, t] : tools_) list.push_back(t);
      server_->broadcast_text(json{{"type", "tools"}, {"tools", list}}.dump(), true);
    }
    tools_dirty_ = false;
  }

  void on_motion(const lamina::MotionStatus& s) {
    motion_json_ = json{{"type", "motion"},
                        {"state", motion_state_name(s.state())},
                        {"plan_hash", s.plan_hash().to_string()},
                        {"program_id", s.program_id().to_string()},
                        {"current_waypoint", s.current_waypoint()},
                        {"waypoint_count", s.waypoint_count()},
                        {"message", s.message().to_string()}};
    server_->broadcast_text(motion_json_->dump());
  }

  void remember(json event) {
    events_.push_back(event);
    if (events_.size() > kEventHistory) events_.pop_front();
    server_->broadcast_text(event.dump());
  }

  void on_stop_seen(const lamina::StopCommand& s) {
    remember(json{{"type", "safety_event"},
                  {"kind", "stop"},
                  {"channel", s.channel().to_string()},
                  {"rule", s.rule().to_string()},
                  {"severity", "stop"},
                  {"message", s.reason().to_string()},
                  {"command_id", s.command_id().to_string()},
                  {"source", s.header().source().to_string()},
                  {"stamp_ns", s.header().stamp_ns()}});
  }

  void on_event(const lamina::SafetyEvent& e) {
    const char* severity = e.severity() == lamina::SAFETY_STOP      ? "stop"
                           : e.severity() == lamina::SAFETY_WARNING ? "warning"
                                                                    : "info";
    remember(json{{"type", "safety_event"},
                  {"kind", "event"},
                  {"channel", e.channel().to_string()},
                  {"rule", e.rule().to_string()},
                  {"severity", severity},
                  {"message", e.message().to_string()},
                  {"values", e.values()},
                  {"armed", e.armed()},
                  {"source", e.header().source().to_string()},
                  {"stamp_ns", e.header().stamp_ns()}});
  }

  void on_safety_status(const lamina::SafetyStatus& s) {
    json j = {{"type", "safety_status"},
              {"monitor_name", s.monitor_name().to_string()},
              {"channel", s.channel().to_string()},
              {"ownership_strength", s.ownership_strength()},
              {"armed", s.armed()},
              {"last_rule", s.last_rule().to_string()},
              {"reason", s.reason().to_string()},
              {"active_plan_hash", s.active_plan_hash().to_string()},
              {"stops", s.stops()}};
    auto& slot = safety_status_[s.monitor_name().to_string()];
    if (slot != j) server_->broadcast_text(j.dump());
    slot = std::move(j);
  }

  void on_heartbeat(const lamina::Heartbeat& h) {
    json j = {{"type", "heartbeat"},
              {"component", h.component_name().to_string()},
              {"component_type", h.component_type().to_string()},
              {"state", lifecycle_name(h.state())},
              {"host", h.host().to_string()},
              {"pid", h.pid()}};
    auto& slot = heartbeats_[h.component_name().to_string()];
    if (slot != j) server_->broadcast_text(j.dump());
    slot = std::move(j);
  }

  std::unique_ptr<WebServer> server_;
  bool slices_ = true;
  std::int64_t telemetry_period_ns_ = 50'000'000;
  std::string operator_id_ = "console";
  std::string url_file_;
  core::Output<lamina::BoundingBox>* box_out_ = nullptr;
  core::Output<lamina::StopCommand>* stop_out_ = nullptr;
  core::Output<lamina::OperatorCommand>* command_out_ = nullptr;

  imaging::VolumeAssembler assembler_;
  std::optional<imaging::Volume> volume_;
  std::string volume_id_;
  std::optional<json> volume_json_;

  std::optional<imaging::BoundingBox> box_;
  std::uint32_t box_revision_ = 0;  // highest revision seen or written: the next edit is above it
  std::uint32_t box_revision_shown_ = 0;  // revision of box_
  std::string box_volume_id_;
  std::string box_source_;
  std::set<std::uint32_t> own_revisions_;  // revisions this console wrote

  WebServer::Payload mesh_frame_, pairs_frame_, path_frame_;
  std::optional<json> path_summary_, registration_json_, motion_json_, robot_json_;
  std::optional<json> tour_json_;      // the robot registration's latest tour
  std::optional<json> approach_json_;  // the offset correction's latest approach
  std::optional<Eigen::Matrix4d> T_image_robot_;
  bool robot_dirty_ = false;
  std::map<std::string, json> tools_;
  bool tools_dirty_ = false;
  std::map<std::string, json> safety_status_, heartbeats_;
  std::map<std::string, json> calibrations_;  // by tool id, the latest
  std::deque<json> events_;
};

}  // namespace

void register_components(core::ComponentRegistry& registry) {
  registry.add<ConsoleComponent>(
      "console", "the surgeon's console: web page (3-D box, plan, robot, stop) bridged to DDS",
      {"bind", "box_file", "operator_id", "port", "slices", "telemetry_hz", "url_file",
       "web_root"});
}

}  // namespace lamina::console
