#include "probe.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <fstream>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "registrationPubSubTypes.h"
#include "robotPubSubTypes.h"

namespace lamina::probe {

namespace {
constexpr uint64_t kFnvOffset = 1469598103934665603ull;
constexpr uint64_t kFnvPrime = 1099511628211ull;

uint64_t fold_bytes(uint64_t h, const void* data, size_t n) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < n; ++i) h = (h ^ p[i]) * kFnvPrime;
  return h;
}
}  // namespace

lamina::RobotState expected_state(uint64_t i) {
  lamina::RobotState s;
  const double t = static_cast<double>(i) * 0.005;
  s.controller_time_s(t);
  for (int k = 0; k < 3; ++k) {
    s.tcp_position_m()[k] = 0.3 + 0.01 * std::sin(t + k);
    s.tcp_rotvec_rad()[k] = 0.1 * std::cos(t * 2 + k);
    s.tcp_force_n()[k] = 5.0 * std::sin(t * 3 + k);
    s.tcp_torque_nm()[k] = 0.2 * k + 1e-3 * static_cast<double>(i);
  }
  for (int k = 0; k < 6; ++k) {
    s.joint_positions_rad()[k] = std::sin(t + 0.5 * k);
    s.joint_speeds_rad_s()[k] = std::cos(t + 0.5 * k);
    s.tcp_speed_m_s()[k] = 1e-3 * k * std::sin(t);
  }
  s.robot_mode(7);
  s.safety_mode(1);
  s.program_running(i % 2 == 0);
  s.current_waypoint(static_cast<uint32_t>(i));
  s.connected(true);
  s.header().frame_id("R");
  return s;
}

lamina::Registration expected_latched() {
  lamina::Registration r;
  r.registration_id("probe-latched");
  for (int k = 0; k < 16; ++k) r.T_robot_image().m()[k] = (k % 5 == 0) ? 1.0 : 0.001 * k;
  r.fre_image_tracker_mm(0.235);
  r.fre_tracker_robot_mm(0.573);
  r.valid(true);
  r.header().frame_id("R");
  return r;
}

uint64_t fold_digest(uint64_t h, const lamina::RobotState& s) {
  const double t = s.controller_time_s();
  h = fold_bytes(h, &t, sizeof t);
  h = fold_bytes(h, s.tcp_position_m().data(), sizeof(double) * 3);
  h = fold_bytes(h, s.tcp_rotvec_rad().data(), sizeof(double) * 3);
  h = fold_bytes(h, s.tcp_force_n().data(), sizeof(double) * 3);
  h = fold_bytes(h, s.tcp_torque_nm().data(), sizeof(double) * 3);
  h = fold_bytes(h, s.joint_positions_rad().data(), sizeof(double) * 6);
  h = fold_bytes(h, s.joint_speeds_rad_s().data(), sizeof(double) * 6);
  h = fold_bytes(h, s.tcp_speed_m_s().data(), sizeof(double) * 6);
  const int32_t modes[2] = {s.robot_mode(), s.safety_mode()};
  h = fold_bytes(h, modes, sizeof modes);
  const uint32_t wp = s.current_waypoint();
  h = fold_bytes(h, &wp, sizeof wp);
  const unsigned char flags =
      static_cast<unsigned char>(s.program_running() * 1 + s.connected() * 2);
  return fold_bytes(h, &flags, 1);
}

uint64_t expected_digest(uint64_t count) {
  uint64_t h = kFnvOffset;
  for (uint64_t i = 1; i <= count; ++i) h = fold_digest(h, expected_state(i));
  return h;
}

namespace {

constexpr uint64_t kMaxDepth = 5000;  // Fast DDS's default max_samples per instance

bool same_content(const lamina::RobotState& a, const lamina::RobotState& b) {
  return fold_digest(kFnvOffset, a) == fold_digest(kFnvOffset, b);
}

class ProbeSource : public core::Component {
 public:
  explicit ProbeSource(core::ComponentContext ctx) : Component(std::move(ctx)) {
    prefix_ = params().get<std::string>("topic_prefix", "lamina/probe");
    count_ = static_cast<uint64_t>(params().get_int("count", 200, 0, 10000000));
    // The stream is durable (latched profile, deep history): a sink that matches the source a
    // moment after the source matched it (discovery is one-sided for a while) still gets the
    // first samples, so the probe checks the data path and not the discovery race.
    core::QosOverrides durable;
    durable.history_depth = static_cast<int32_t>(std::clamp<uint64_t>(count_, 1, kMaxDepth));
    samples_ =
        &declare_output<lamina::RobotStatePubSubType>(prefix_ + "/samples", "latched", durable);
    latched_ = &declare_output<lamina::RegistrationPubSubType>(prefix_ + "/latched", "latched");
  }

 protected:
  void on_configure() override {
    rate_hz_ = params().get_double("rate_hz", 200.0, 0.1, 10000.0);
    min_readers_ = static_cast<int32_t>(params().get_int("wait_for_readers", 1, 0, 64));
    exit_when_done_ = params().get<bool>("exit_when_done", false);
  }

  void on_start() override {
    auto latched = expected_latched();
    latched_->publish(latched);
    add_timer(std::chrono::nanoseconds(static_cast<int64_t>(1e9 / rate_hz_)), [this] { tick(); });
  }

 private:
  void tick() {
    // The latched value reaches a reader only once that reader has matched its writer
    // (discovery matches each writer on its own): remember when every reader has it, so that
    // the source does not leave a split sink without it (seen in ctest beside other tests).
    if (!latched_delivered_ && latched_->matched_readers() >= min_readers_ &&
        latched_->wait_for_acknowledgments(std::chrono::milliseconds(0))) {
      latched_delivered_ = true;
    }
    if (count_ > 0 && sent_ >= count_) {
      if (exit_when_done_ && !exit_requested_ && latched_delivered_ &&
          samples_->wait_for_acknowledgments(std::chrono::milliseconds(10))) {
        exit_requested_ = true;
        log().info("sent {} samples and the latched value, all acknowledged", sent_);
        request_shutdown(0);
      }
      return;
    }
    if (samples_->matched_readers() < min_readers_) return;  // not before someone listens
    auto s = expected_state(sent_ + 1);
    if (samples_->publish(s)) ++sent_;
  }

  std::string prefix_;
  uint64_t count_ = 0;
  uint64_t sent_ = 0;
  double rate_hz_ = 200;
  int32_t min_readers_ = 1;
  bool exit_when_done_ = false;
  bool exit_requested_ = false;
  bool latched_delivered_ = false;
  core::Output<lamina::RobotState>* samples_ = nullptr;
  core::Output<lamina::Registration>* latched_ = nullptr;
};

class ProbeSink : public core::Component {
 public:
  explicit ProbeSink(core::ComponentContext ctx) : Component(std::move(ctx)) {
    prefix_ = params().get<std::string>("topic_prefix", "lamina/probe");
    expect_ = static_cast<uint64_t>(params().get_int("expect", 200, 1, 10000000));
    core::QosOverrides durable;
    durable.history_depth = static_cast<int32_t>(std::min<uint64_t>(expect_, kMaxDepth));
    declare_input<lamina::RobotStatePubSubType>(
        prefix_ + "/samples", "latched",
        [this](const lamina::RobotState& s, const core::SampleMeta&) { on_sample(s); }, durable);
    declare_input<lamina::RegistrationPubSubType>(
        prefix_ + "/latched", "latched",
        [this](const lamina::Registration& r, const core::SampleMeta&) {
          const auto want = expected_latched();
          latched_ok_ = r.registration_id() == want.registration_id() &&
                        r.T_robot_image().m() == want.T_robot_image().m() &&
                        r.fre_tracker_robot_mm() == want.fre_tracker_robot_mm();
          latched_seen_ = true;
          check_done();
        });
  }

 protected:
  void on_configure() override {
    summary_path_ = params().get<std::string>("summary", "");
    timeout_s_ = params().get_double("timeout_s", 60.0, 0.1, 86400.0);
    exit_when_done_ = params().get<bool>("exit_when_done", true);
  }

  void on_start() override {
    started_ = std::chrono::steady_clock::now();
    add_timer(std::chrono::milliseconds(100), [this] {
      if (!done_ &&
          std::chrono::steady_clock::now() - started_ > std::chrono::duration<double>(timeout_s_)) {
        log().error("timed out after {} s with {}/{} samples", timeout_s_, received_, expect_);
        finish(false);
      }
    });
  }

  void on_stop() noexcept override {
    if (!done_) finish(false);
  }

 private:
  void on_sample(const lamina::RobotState& s) {
    if (done_) return;
    ++received_;
    const uint64_t seq = s.header().seq();
    if (seq != last_seq_ + 1) in_order_ = false;
    last_seq_ = seq;
    if (!same_content(s, expected_state(seq))) ++mismatches_;
    digest_ = fold_digest(digest_, s);
    check_done();
  }

  void check_done() {
    if (!done_ && received_ >= expect_ && latched_seen_) finish(true);
  }

  void finish(bool complete) {
    done_ = true;
    const bool ok = complete && in_order_ && mismatches_ == 0 && latched_ok_ &&
                    digest_ == expected_digest(expect_);
    nlohmann::json j = {{"received", received_},
                        {"expected", expect_},
                        {"in_order", in_order_},
                        {"mismatches", mismatches_},
                        {"latched_ok", latched_ok_},
                        {"digest", digest_},
                        {"expected_digest", expected_digest(expect_)},
                        {"ok", ok}};
    if (!summary_path_.empty()) {
      std::ofstream(summary_path_) << j.dump(2) << "\n";
    }
    log().info("probe {}: {}", ok ? "ok" : "FAILED", j.dump());
    if (exit_when_done_) request_shutdown(ok ? 0 : 1);
  }

  std::string prefix_;
  std::string summary_path_;
  uint64_t expect_ = 200;
  double timeout_s_ = 60;
  bool exit_when_done_ = true;
  std::chrono::steady_clock::time_point started_;
  uint64_t received_ = 0;
  uint64_t last_seq_ = 0;
  uint64_t mismatches_ = 0;
  uint64_t digest_ = kFnvOffset;
  bool in_order_ = true;
  bool latched_seen_ = false;
  bool latched_ok_ = false;
  bool done_ = false;
};

}  // namespace

void register_components(core::ComponentRegistry& registry) {
  registry.add<ProbeSource>(
      "probe_source", "publishes a deterministic RobotState stream and a latched Registration",
      {"count", "exit_when_done", "rate_hz", "topic_prefix", "wait_for_readers"});
  registry.add<ProbeSink>("probe_sink",
                          "checks the probe stream value by value and writes a JSON summary",
                          {"exit_when_done", "expect", "summary", "timeout_s", "topic_prefix"});
}

}  // namespace lamina::probe
