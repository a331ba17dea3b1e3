// Glue: TrackerSession callbacks -> ToolPose / TrackerFrame samples. The session's polling
// thread only posts to the component's executor; samples are built and written there.
#include "lamina/ndi_adapter/ndi_component.hpp"

#include <Eigen/Geometry>
#include <spdlog/spdlog.h>

#include <cmath>
#include <optional>
#include <memory>

#include "lamina/core/realtime.hpp"
#include "lamina/ndi_adapter/client.hpp"
#include "lamina/ndi_adapter/rom.hpp"
#include "trackerPubSubTypes.h"

namespace lamina::ndi {

namespace {

lamina::ToolStatus to_status(const HandleRecord& r) {
  switch (r.state) {
    case HandleRecord::State::Missing:
      return lamina::TOOL_MISSING;
    case HandleRecord::State::Disabled:
      return lamina::TOOL_DISABLED;
    case HandleRecord::State::Valid:
      break;
  }
  if (r.out_of_volume()) return lamina::TOOL_OUT_OF_VOLUME;
  if (r.partially_out_of_volume()) return lamina::TOOL_PARTIALLY_OUT_OF_VOLUME;
  return lamina::TOOL_VALID;
}

Eigen::Isometry3d to_isometry(const HandleRecord& r) {
  Eigen::Quaterniond q(r.q_tracker_tool[0], r.q_tracker_tool[1], r.q_tracker_tool[2],
                       r.q_tracker_tool[3]);
  q.normalize();  // the device rounds to 1e-4 and does not renormalise
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.toRotationMatrix();
  T.translation() = Eigen::Vector3d(r.p_tool_in_tracker_mm[0], r.p_tool_in_tracker_mm[1],
                                    r.p_tool_in_tracker_mm[2]);
  return T;
}

lamina::Pose to_pose(const Eigen::Isometry3d& T) {
  lamina::Pose p;
  const Eigen::Quaterniond q(T.rotation());
  p.position_mm().x(T.translation().x());
  p.position_mm().y(T.translation().y());
  p.position_mm().z(T.translation().z());
  p.orientation().w(q.w());
  p.orientation().x(q.x());
  p.orientation().y(q.y());
  p.orientation().z(q.z());
  return p;
}

lamina::Pose zero_pose() {
  lamina::Pose p;
  p.orientation().w(1.0);
  return p;
}

class NdiAdapterComponent : public core::Component {
 public:
  explicit NdiAdapterComponent(core::ComponentContext ctx) : Component(std::move(ctx)) {
    const auto prefix = params().get<std::string>("topic_prefix", "lamina/tracker");
    rate_hz_ = params().get_double("rate_hz", 20.0, 1.0, 500.0);
    core::QosOverrides deadline;
    deadline.deadline = std::chrono::nanoseconds(static_cast<int64_t>(3e9 / rate_hz_));
    pose_out_ =
        &declare_output<lamina::ToolPosePubSubType>(prefix + "/tool_pose", "telemetry", deadline);
    frame_out_ =
        &declare_output<lamina::TrackerFramePubSubType>(prefix + "/frame", "telemetry", deadline);
  }

 protected:
  void on_configure() override {
    SessionOptions o;
    o.rate_hz = rate_hz_;
    realtime_priority_ = static_cast<int>(params().get_int("realtime_priority", 65, 0, 99));
    o.realtime_priority = realtime_priority_;
    auto& c = o.client;
    c.transport = params().get_choice("transport", "serial", {"serial", "tcp"});
    if (c.transport == "serial") {
      c.device = params().require<std::string>("device");
      c.baud = static_cast<int>(params().get_int("baud", 115200, 9600, 1228739));
      try {
        comm_baud_code(c.baud);
      } catch (const NdiError& e) {
        params().fail("baud", e.what());
      }
    } else {
      c.host = params().get<std::string>("host", "127.0.0.1");
      c.port = static_cast<int>(params().get_int("port", 8765, 1, 65535));
    }
    c.mode = params().get_choice("mode", "bx", {"bx", "tx"}) == "tx" ? TrackingMode::TX
                                                                     : TrackingMode::BX;
    const auto option = params().get<std::string>("reply_option", "0801");
    if (option.size() != 4 ||
        option.find_first_not_of("0123456789abcdefABCDEF") != std::string::npos) {
      params().fail("reply_option", "must be 4 hex digits, got '" + option + "'");
    }
    c.reply_option = static_cast<uint16_t>(std::stoul(option, nullptr, 16));
    if ((c.reply_option & reply_option::kTransform) == 0)
      params().fail("reply_option", "must include 0001 (transforms)");
    base_tool_id_ = params().get<std::string>("base_tool_id", "M_B");
    const YAML::Node tools = params().get<YAML::Node>("tools", YAML::Node());
    if (!tools || !tools.IsSequence() || tools.size() == 0) {
      params().fail(
          "tools",
          "must be a list of {tool_id, rom} (rom: a .rom path or builtin:M_B|M_R|M_P|M_RB)");
    }
    for (const auto& t : tools) {
      ToolConfig tc;
      try {
        tc.tool_id = t["tool_id"].as<std::string>();
        tc.rom = t["rom"] ? t["rom"].as<std::string>() : "builtin:" + tc.tool_id;
      } catch (const YAML::Exception&) {
        params().fail("tools", "each entry needs tool_id (and rom)");
      }
      if (tc.tool_id.empty() || tc.tool_id.size() > 32)
        params().fail("tools", "tool_id must have 1 to 32 characters");
      for (const auto& other : c.tools) {
        if (other.tool_id == tc.tool_id)
          params().fail("tools", "tool_id '" + tc.tool_id + "' appears twice");
      }
      try {
        load_rom(tc.rom);  // a missing file is a configuration error, not a link fault
      } catch (const NdiError& e) {
        params().fail("tools", e.what());
      }
      c.tools.push_back(tc);
    }
    options_ = o;
  }

  void on_start() override {
    session_ = std::make_unique<TrackerSession>(
        options_, [this](const TrackerFrameData& f) { post([this, f] { publish_frame(f); }); },
        [this](const LinkEvent& e) { post([this, e] { on_link(e); }); },
        [this](const std::string& line) { log().info("{}", line); });
    session_->start();
    // The component thread converts and publishes every frame: SCHED_FIFO too, so that the
    // poses keep flowing when normal processes fill both CPUs.
    post([this] {
      const std::string why = core::try_realtime_priority(realtime_priority_);
      if (why.empty()) {
        log().info("polling and component threads at SCHED_FIFO {}", realtime_priority_);
      } else {
        log().warn("SCHED_FIFO {} for the component thread: {} (normal priority)",
                   realtime_priority_, why);
      }
    });
  }

  void on_stop() noexcept override {
    if (session_) session_->stop();
  }

 private:
  void on_link(const LinkEvent& e) {
    switch (e.kind) {
      case LinkEvent::Kind::Connected:
        log().info("tracking {} tool(s) over {}", options_.client.tools.size(), e.message);
        link_up_ = true;
        break;
      case LinkEvent::Kind::Lost:
        log().error("tracker link lost: {}; reconnecting", e.message);
        link_up_ = false;
        publish_all_missing();
        break;
      case LinkEvent::Kind::ConnectFailed:
        if (connect_failures_++ % 20 == 0)
          log().warn("cannot connect to the tracker: {}", e.message);
        break;
    }
  }

  void publish_all_missing() {
    TrackerFrameData f;
    f.frame_number = last_frame_number_;
    for (const auto& t : options_.client.tools) {
      ToolSample s;
      s.tool_id = t.tool_id;
      s.record.state = HandleRecord::State::Missing;
      f.tools.push_back(s);
    }
    publish_frame(f);
  }

  void publish_frame(const TrackerFrameData& f) {
    last_frame_number_ = f.frame_number;
    std::optional<Eigen::Isometry3d> T_tracker_base;
    for (const auto& s : f.tools) {
      if (s.tool_id == base_tool_id_ && to_status(s.record) == lamina::TOOL_VALID)
        T_tracker_base = to_isometry(s.record);
    }
    lamina::TrackerFrame frame;
    frame.frame_number(f.frame_number);
    frame.header().frame_id("tracker");
    for (const auto& s : f.tools) {
      lamina::ToolPose p;
      p.tool_id(s.tool_id);
      p.header().frame_id("tracker");
      p.port_handle(s.port_handle);
      p.status(to_status(s.record));
      p.rms_error_mm(s.record.state == HandleRecord::State::Valid ? s.record.rms_error_mm : 0.0);
      p.frame_number(s.record.frame_number);
      p.pose_camera(zero_pose());
      p.pose_base(zero_pose());
      p.relative_valid(false);
      if (s.record.state == HandleRecord::State::Valid) {
        const Eigen::Isometry3d T_tracker_tool = to_isometry(s.record);
        p.pose_camera(to_pose(T_tracker_tool));
        if (T_tracker_base && p.status() == lamina::TOOL_VALID) {
          p.pose_base(to_pose(T_tracker_base->inverse() * T_tracker_tool));
          p.relative_valid(true);
        }
      }
      pose_out_->publish(p);
      frame.tools().push_back(p);
    }
    frame_out_->publish(frame);
  }

  double rate_hz_ = 20;
  int realtime_priority_ = 65;
  std::string base_tool_id_;
  SessionOptions options_;
  std::unique_ptr<TrackerSession> session_;
  core::Output<lamina::ToolPose>* pose_out_ = nullptr;
  core::Output<lamina::TrackerFrame>* frame_out_ = nullptr;
  bool link_up_ = false;
  uint64_t connect_failures_ = 0;
  uint32_t last_frame_number_ = 0;
};

}  // namespace

void register_components(core::ComponentRegistry& registry) {
  registry.add<NdiAdapterComponent>(
      "ndi_adapter", "NDI optical tracker (Polaris serial / Vega TCP) -> ToolPose",
      {"base_tool_id", "baud", "device", "host", "mode", "port", "rate_hz", "realtime_priority",
       "reply_option", "tools", "topic_prefix", "transport"});
}

}  // namespace lamina::ndi
