// The console component's glue over real Fast DDS on loopback (its own domain) and a real
// WebSocket client (Boost.Beast) on 127.0.0.1: a box edit becomes a BoundingBox, a stop a
// StopCommand, bad messages an error and nothing on DDS; a SurfaceMesh reaches the browser as
// a binary frame with the same arrays; the robot's TCP is sent in the image frame through the
// registration's T_robot_image; execute goes out only for the latest verified plan.
#include <gtest/gtest.h>

#include <chrono>
#include <condition_variable>
#include <cstring>
#include <deque>
#include <functional>
#include <cmath>
#include <mutex>
#include <filesystem>
#include <fstream>
#include <thread>

#include <boost/asio/ip/tcp.hpp>
#include <boost/beast/core.hpp>
#include <boost/beast/websocket.hpp>
#include <nlohmann/json.hpp>

#include "imagingPubSubTypes.h"
#include "lamina/console/console_component.hpp"
#include "lamina/console/messages.hpp"
#include "lamina/core/host.hpp"
#include "planningPubSubTypes.h"
#include "process.hpp"
#include "registrationPubSubTypes.h"
#include "robotPubSubTypes.h"
#include "safetyPubSubTypes.h"
#include "test_components.hpp"

namespace asio = boost::asio;
namespace beast = boost::beast;
namespace websocket = beast::websocket;
using tcp = asio::ip::tcp;
using namespace std::chrono_literals;
using nlohmann::json;

namespace lamina::console {
namespace {

// Writes what the console reads.
class World : public core::Component {
 public:
  explicit World(core::ComponentContext ctx) : Component(std::move(ctx)) {
    mesh = &declare_output<lamina::SurfaceMeshPubSubType>("lamina/roi/mesh", "latched");
    registration =
        &declare_output<lamina::RegistrationPubSubType>("lamina/registration/result", "latched");
    core::QosOverrides telemetry;
    telemetry.deadline = std::chrono::milliseconds(24);
    robot =
        &declare_output<lamina::RobotStatePubSubType>("lamina/robot/state", "telemetry", telemetry);
    path = &declare_output<lamina::GrindingPathPubSubType>("lamina/planner/path", "latched");
    calibration = &declare_output<lamina::ToolCalibrationPubSubType>(
        "lamina/registration/tool_calibration", "latched");
  }
  core::Output<lamina::SurfaceMesh>* mesh = nullptr;
  core::Output<lamina::Registration>* registration = nullptr;
  core::Output<lamina::RobotState>* robot = nullptr;
  core::Output<lamina::GrindingPath>* path = nullptr;
  core::Output<lamina::ToolCalibration>* calibration = nullptr;
};

// A WebSocket client whose own thread reads every message into a queue.
class Browser {
 public:
  explicit Browser(const std::string& url) : ws_(ioc_) {
    const auto port = static_cast<std::uint16_t>(std::stoi(url.substr(url.rfind(':') + 1)));
    ws_.next_layer().connect(tcp::endpoint(asio::ip::make_address("127.0.0.1"), port));
    ws_.handshake("127.0.0.1", "/ws");
    reader_ = std::thread([this] {
      for (;;) {
        beast::flat_buffer buf;
        beast::error_code ec;
        ws_.read(buf, ec);
        std::lock_guard<std::mutex> lock(m_);
        if (ec) {
          closed_ = true;
          cv_.notify_all();
          return;
        }
        queue_.emplace_back(!ws_.got_text(), beast::buffers_to_string(buf.data()));
        cv_.notify_all();
      }
    });
  }
  ~Browser() {
    beast::error_code ec;
    ws_.next_layer().shutdown(tcp::socket::shutdown_both, ec);
    ws_.next_layer().close(ec);
    reader_.join();
  }
  void send(const std::string& text) {
    std::lock_guard<std::mutex> lock(write_m_);
    ws_.write(asio::buffer(text));
  }
  // Takes messages until pred accepts one (binary?, data); `tick` runs every 100 ms meanwhile.
  bool read_until(const std::function<bool(bool, const std::string&)>& pred,
                  std::chrono::seconds timeout, const std::function<void()>& tick = {}) {
    const auto deadline = std::chrono::steady_clock::now() + timeout;
    std::unique_lock<std::mutex> lock(m_);
    while (std::chrono::steady_clock::now() < deadline) {
      while (!queue_.empty()) {
        auto [binary, data] = std::move(queue_.front());
        queue_.pop_front();
        lock.unlock();
        const bool done = pred(binary, data);
        lock.lock();
        if (done) return true;
      }
      if (closed_) return false;
      if (tick) {
        lock.unlock();
        tick();
        lock.lock();
      }
      cv_.wait_for(lock, 100ms);
    }
    return false;
  }
  // The first text message of `type` (and, when `key` is given, whose `key` is `value`); null
  // after the timeout. `path_drawn`, when given, is set if a path frame (the 3-D view's plan)
  // came on the way.
  json read_message(const std::string& type, std::chrono::seconds timeout,
                    const std::string& key = "", const std::string& value = "",
                    bool* path_drawn = nullptr) {
    json shown;
    read_until(
        [&](bool binary, const std::string& d) {
          if (binary) {
            if (path_drawn && decode_frame(d).header["kind"] == "path") *path_drawn = true;
            return false;
          }
          const auto j = json::parse(d);
          if (j["type"] == type && (key.empty() || j[key] == value)) shown = j;
          return !shown.is_null();
        },
        timeout);
    return shown;
  }

 private:
  asio::io_context ioc_;
  websocket::stream<tcp::socket> ws_;
  std::thread reader_;
  std::mutex m_, write_m_;
  std::condition_variable cv_;
  std::deque<std::pair<bool, std::string>> queue_;
  bool closed_ = false;
};

class ConsoleComponentTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::temp_dir("console-component");
    std::filesystem::create_directories(dir_ + "/web/app");
    std::ofstream(dir_ + "/web/app/index.html") << "<html></html>";
    register_components(registry_);
    registry_.add<World>("world", "");
    registry_.add<testing::Collector<lamina::BoundingBoxPubSubType>>("box_collector", "");
    registry_.add<testing::Collector<lamina::StopCommandPubSubType>>("stop_collector", "");
    registry_.add<testing::Collector<lamina::OperatorCommandPubSubType>>("command_collector", "");
    core::HostOptions ho;
    ho.domain_id = testing::test_domain("console-component");
    ho.participant_name = "console_component_test";
    ho.heartbeats = false;
    host_ = std::make_unique<core::Host>(ho);
    world_ = dynamic_cast<World*>(
        &host_->add(registry_, {"world", "world", YAML::Node(YAML::NodeType::Map)}));
    boxes_ = dynamic_cast<testing::Collector<lamina::BoundingBoxPubSubType>*>(&host_->add(
        registry_, {"boxes", "box_collector",
                    core::make_params({{"topic", "lamina/roi/box"}, {"profile", "command"}})}));
    stops_ = dynamic_cast<testing::Collector<lamina::StopCommandPubSubType>*>(&host_->add(
        registry_, {"stops", "stop_collector",
                    core::make_params({{"topic", "lamina/safety/stop"}, {"profile", "safety"}})}));
    commands_ = dynamic_cast<testing::Collector<lamina::OperatorCommandPubSubType>*>(&host_->add(
        registry_,
        {"commands", "command_collector",
         core::make_params({{"topic", "lamina/operator/command"}, {"profile", "command"}})}));
    host_->add(registry_, {"console", "console",
                           core::make_params({{"web_root", dir_ + "/web"},
                                              {"url_file", dir_ + "/url"},
                                              {"slices", false},
                                              {"telemetry_hz", 50.0}})});
    host_->configure_all();
    host_->start_all();
    std::ifstream(dir_ + "/url") >> url_;
    ASSERT_EQ(url_.rfind("http://127.0.0.1:", 0), 0u) << url_;
    ASSERT_TRUE(boxes_->wait_until([&] { return boxes_->matched_writers >= 1; }, 10s));
    ASSERT_TRUE(stops_->wait_until([&] { return stops_->matched_writers >= 1; }, 10s));
    ASSERT_TRUE(commands_->wait_until([&] { return commands_->matched_writers >= 1; }, 10s));
  }
  void TearDown() override { host_->stop_all(); }

  std::string dir_, url_;
  core::ComponentRegistry registry_;
  std::unique_ptr<core::Host> host_;
  World* world_ = nullptr;
  testing::Collector<lamina::BoundingBoxPubSubType>* boxes_ = nullptr;
  testing::Collector<lamina::StopCommandPubSubType>* stops_ = nullptr;
  testing::Collector<lamina::OperatorCommandPubSubType>* commands_ = nullptr;
};

TEST_F(ConsoleComponentTest, BoxEditBecomesABoundingBoxAndBadInputOnlyAnError) {
  Browser b(url_);
  b.send(
      R"({"type":"box","edit_id":3,"box_id":"b","bounds_mm":[-1,1,-2,2,-3,3],"T_image_box":[1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1]})");
  b.send(
      R"({"type":"box","edit_id":4,"box_id":"b","bounds_mm":[1,-1,-2,2,-3,3],"T_image_box":[1,0,0,0,0,1,0,0,0,0,1,0,0,0,0,1]})");
  b.send("{{{");
  std::uint32_t revision = 0;
  int errors = 0;
  ASSERT_TRUE(b.read_until(
      [&](bool binary, const std::string& d) {
        if (binary) return false;
        const auto j = json::parse(d);
        if (j["type"] == "box_ack" && j["edit_id"] == 3)
          revision = j["revision"].get<std::uint32_t>();
        if (j["type"] == "error") ++errors;
        return revision > 0 && errors == 2;
      },
      10s));
  ASSERT_TRUE(boxes_->wait_until([&] { return !boxes_->samples.empty(); }, 10s));
  std::this_thread::sleep_for(300ms);  // a wrongly published bad box would be here by now
  std::lock_guard<std::mutex> lock(boxes_->mutex());
  ASSERT_EQ(boxes_->samples.size(), 1u) << "only the valid edit is published";
  EXPECT_EQ(boxes_->samples[0].revision(), revision);
  EXPECT_EQ(boxes_->samples[0].box_id().to_string(), "b");
  EXPECT_DOUBLE_EQ(boxes_->samples[0].bounds_mm()[5], 3.0);
}

TEST_F(ConsoleComponentTest, StopBecomesAStopCommandOnTheOperatorChannel) {
  Browser b(url_);
  b.send(R"({"type":"stop"})");
  ASSERT_TRUE(stops_->wait_until([&] { return !stops_->samples.empty(); }, 10s));
  std::lock_guard<std::mutex> lock(stops_->mutex());
  EXPECT_EQ(stops_->samples[0].channel().to_string(), "operator");
  EXPECT_EQ(stops_->samples[0].kind(), lamina::STOP_MOTION);
}

// The speed override slider becomes the adapter's command with the fraction the surgeon set.
TEST_F(ConsoleComponentTest, SpeedOverrideBecomesASpeedSliderCommand) {
  Browser b(url_);
  b.send(R"({"type":"speed_override","fraction":0.4})");
  ASSERT_TRUE(commands_->wait_until([&] { return !commands_->samples.empty(); }, 10s));
  std::lock_guard<std::mutex> lock(commands_->mutex());
  EXPECT_EQ(commands_->samples[0].action(), lamina::OPERATOR_SET_SPEED_SLIDER);
  EXPECT_EQ(commands_->samples[0].speed_fraction(), 0.4);
}

// The calibrate button starts the registration component's live pivot of the probe; its answer
// (one per tool, the latest) is shown with the tip and residual, a refusal with its reason.
TEST_F(ConsoleComponentTest, CalibrateBecomesACommandAndEachToolsResultIsShown) {
  Browser b(url_);
  b.send(R"({"type":"calibrate","tool_id":"M_P","duration_s":8})");
  ASSERT_TRUE(commands_->wait_until([&] { return !commands_->samples.empty(); }, 10s));
  {
    std::lock_guard<std::mutex> lock(commands_->mutex());
    EXPECT_EQ(commands_->samples[0].action(), lamina::OPERATOR_CALIBRATE_TOOL);
    EXPECT_EQ(commands_->samples[0].tool_id().to_string(), "M_P");
    EXPECT_EQ(commands_->samples[0].duration_s(), 8.0);
  }
  lamina::ToolCalibration refused;
  refused.tool_id("M_P");
  refused.accepted(false);
  refused.refusal("only 3 diverse poses");
  refused.t_tool_tip_mm().x(std::nan(""));
  ASSERT_TRUE(world_->calibration->publish(refused));
  json shown;
  ASSERT_TRUE(b.read_until(
      [&](bool binary, const std::string& d) {
        if (binary) return false;
        const auto j = json::parse(d);
        if (j["type"] == "tool_calibration") shown = j;
        return !shown.is_null();
      },
      10s));
  EXPECT_FALSE(shown["accepted"].get<bool>());
  EXPECT_EQ(shown["refusal"], "only 3 diverse poses");
  EXPECT_FALSE(shown.contains("t_tool_tip_mm"));  // a refused offset is never shown as a tip

  lamina::ToolCalibration accepted;
  accepted.tool_id("M_P");
  accepted.accepted(true);
  accepted.t_tool_tip_mm().z(-160.1);
  accepted.residual_rms_mm(0.21);
  accepted.pose_count(12);
  accepted.poses_seen(300);
  ASSERT_TRUE(world_->calibration->publish(accepted));
  // A browser that connects later is given each tool's latest result.
  Browser late(url_);
  shown = json();
  ASSERT_TRUE(late.read_until(
      [&](bool binary, const std::string& d) {
        if (binary) return false;
        const auto j = json::parse(d);
        if (j["type"] == "tool_calibration" && j["accepted"].get<bool>()) shown = j;
        return !shown.is_null();
      },
      10s));
  EXPECT_DOUBLE_EQ(shown["t_tool_tip_mm"][2].get<double>(), -160.1);
  EXPECT_EQ(shown["pose_count"], 12);
  EXPECT_EQ(shown["poses_seen"], 300);
}

// The correct-offset button asks the planner for the approach; the approach is shown (not drawn
// as the plan) and "run approach" executes it; the registration shows the correction.
TEST_F(ConsoleComponentTest, CorrectOffsetAsksForTheApproachWhichRunsLikeAPlanAndTheShiftIsShown) {
  Browser b(url_);
  b.send(R"({"type":"correct_offset"})");
  ASSERT_TRUE(commands_->wait_until([&] { return !commands_->samples.empty(); }, 10s));
  {
    std::lock_guard<std::mutex> lock(commands_->mutex());
    EXPECT_EQ(commands_->samples[0].action(), lamina::OPERATOR_CORRECT_OFFSET);
  }
  lamina::GrindingPath approach;
  approach.plan_hash("approach-1");
  approach.purpose(lamina::PATH_CONTACT_APPROACH);
  approach.verified(true);
  approach.v_min_mm_s(2.0);
  approach.contact_force_n(1.0);
  approach.contact_expected_robot_mm().z(192.4);
  for (int i = 0; i < 3; ++i) approach.waypoints().push_back(lamina::Waypoint());
  ASSERT_TRUE(world_->path->publish(approach));
  bool drawn_as_plan = false;
  json shown = b.read_message("approach", 10s, "", "", &drawn_as_plan);
  ASSERT_FALSE(shown.is_null());
  EXPECT_EQ(shown["plan_hash"], "approach-1");
  EXPECT_DOUBLE_EQ(shown["contact_expected_robot_mm"][2].get<double>(), 192.4);
  EXPECT_FALSE(drawn_as_plan) << "the approach replaced the plan in the 3-D view";
  b.send(R"({"type":"execute","plan_hash":"approach-1"})");
  ASSERT_TRUE(commands_->wait_until([&] { return commands_->samples.size() >= 2; }, 10s));
  {
    std::lock_guard<std::mutex> lock(commands_->mutex());
    EXPECT_EQ(commands_->samples[1].action(), lamina::OPERATOR_EXECUTE);
    EXPECT_EQ(commands_->samples[1].plan_hash().to_string(), "approach-1");
  }
  lamina::Registration r;
  r.registration_id("CT/r3");
  r.valid(true);
  r.offset_correction_mm(0.31);
  r.tracker_robot_method("probe_touch");
  ASSERT_TRUE(world_->registration->publish(r));
  shown = b.read_message("registration", 10s, "registration_id", "CT/r3");
  ASSERT_FALSE(shown.is_null());
  EXPECT_DOUBLE_EQ(shown["offset_correction_mm"].get<double>(), 0.31);
}

// The register-robot button asks the planner for the tour and the registration component to
// collect; the tour is shown (not drawn as the plan) and "run tour" executes it; the answer shows
// every stage of the chain, or the refusal.
TEST_F(ConsoleComponentTest, RegisterRobotAsksForTheTourWhichRunsLikeAPlanAndTheChainIsShown) {
  Browser b(url_);
  b.send(R"({"type":"register_robot","duration_s":90})");
  ASSERT_TRUE(commands_->wait_until([&] { return !commands_->samples.empty(); }, 10s));
  {
    std::lock_guard<std::mutex> lock(commands_->mutex());
    EXPECT_EQ(commands_->samples[0].action(), lamina::OPERATOR_REGISTER_ROBOT);
    EXPECT_EQ(commands_->samples[0].duration_s(), 90.0);
  }
  lamina::GrindingPath tour;
  tour.plan_hash("tour-1");
  tour.purpose(lamina::PATH_ROBOT_REGISTRATION);
  tour.verified(true);
  tour.v_max_mm_s(50);
  tour.dwell_s(2.5);
  for (int i = 0; i < 8; ++i) {
    lamina::Waypoint w;
    w.tip_robot_mm().x(-480.0 + i);
    tour.waypoints().push_back(w);
  }
  ASSERT_TRUE(world_->path->publish(tour));
  bool drawn_as_plan = false;
  json shown = b.read_message("tour", 10s, "", "", &drawn_as_plan);
  ASSERT_FALSE(shown.is_null());
  EXPECT_EQ(shown["plan_hash"], "tour-1");
  EXPECT_EQ(shown["stations_robot_mm"].size(), 8u);
  EXPECT_FALSE(drawn_as_plan) << "the tour replaced the plan in the 3-D view";
  b.send(R"({"type":"execute","plan_hash":"tour-1"})");
  std::string answer;
  b.read_until(
      [&](bool binary, const std::string& d) {
        if (!binary &&
            (d.find("command_ack") != std::string::npos || d.find("error") != std::string::npos))
          answer = d;
        return !answer.empty();
      },
      5s);
  ASSERT_TRUE(commands_->wait_until([&] { return commands_->samples.size() >= 2; }, 10s)) << answer;
  {
    std::lock_guard<std::mutex> lock(commands_->mutex());
    EXPECT_EQ(commands_->samples[1].action(), lamina::OPERATOR_EXECUTE);
    EXPECT_EQ(commands_->samples[1].plan_hash().to_string(), "tour-1");
  }
  lamina::Registration r;
  r.registration_id("CT/r2");
  r.valid(false);
  r.refusal("robot registration refused: station 4 lies 4.98 mm from where the others put it");
  r.tracker_robot_method("none");
  ASSERT_TRUE(world_->registration->publish(r));
  shown = b.read_message("registration", 10s, "registration_id", "CT/r2");
  ASSERT_FALSE(shown.is_null());
  EXPECT_FALSE(shown["valid"].get<bool>());
  EXPECT_NE(shown["refusal"].get<std::string>().find("station 4"), std::string::npos);
  EXPECT_EQ(shown["tracker_robot_method"], "none");
}

// The execute button's message carries the plan hash the page shows; the console sends an
// OPERATOR_EXECUTE only when that is the latest plan it received and that plan is verified.
TEST_F(ConsoleComponentTest, ExecuteGoesOutOnlyForTheLatestVerifiedPlan) {
  Browser b(url_);
  std::vector<std::string> errors;
  auto expect_refused = [&](const std::string& hash, const std::string& why) {
    const std::size_t before = errors.size();
    b.send(R"({"type":"execute","plan_hash":")" + hash + R"("})");
    ASSERT_TRUE(b.read_until(
        [&](bool binary, const std::string& d) {
          if (binary) return false;
          const auto j = json::parse(d);
          if (j["type"] == "error") errors.push_back(j.dump());
          return errors.size() > before;
        },
        10s))
        << why;
    EXPECT_NE(errors.back().find(hash), std::string::npos)
        << "the error names the plan: " << errors.back();
  };
  expect_refused("plan-a", "no plan received yet");

  lamina::GrindingPath unverified;
  unverified.plan_hash("plan-a");
  unverified.verified(false);
  ASSERT_TRUE(world_->path->publish(unverified));
  ASSERT_TRUE(b.read_until(
      [&](bool binary, const std::string& d) {
        return binary && decode_frame(d).header["kind"] == "path";
      },
      10s));
  expect_refused("plan-a", "the plan is not verified");

  lamina::GrindingPath verified;
  verified.plan_hash("plan-b");
  verified.verified(true);
  ASSERT_TRUE(world_->path->publish(verified));
  ASSERT_TRUE(b.read_until(
      [&](bool binary, const std::string& d) {
        return binary && decode_frame(d).header["kind"] == "path" &&
               decode_frame(d).header["plan_hash"] == "plan-b";
      },
      10s));
  expect_refused("plan-a", "an older plan's hash");
  std::this_thread::sleep_for(300ms);  // a wrongly sent command would have arrived by now
  {
    std::lock_guard<std::mutex> lock(commands_->mutex());
    EXPECT_TRUE(commands_->samples.empty()) << "a refused execute reached DDS";
  }

  b.send(R"({"type":"execute","plan_hash":"plan-b"})");
  ASSERT_TRUE(commands_->wait_until([&] { return !commands_->samples.empty(); }, 10s));
  std::lock_guard<std::mutex> lock(commands_->mutex());
  ASSERT_EQ(commands_->samples.size(), 1u);
  EXPECT_EQ(commands_->samples[0].action(), lamina::OPERATOR_EXECUTE);
  EXPECT_EQ(commands_->samples[0].plan_hash().to_string(), "plan-b");
  EXPECT_EQ(commands_->samples[0].operator_id().to_string(), "console");
}

TEST_F(ConsoleComponentTest, MeshArrivesAsABinaryFrameWithTheSameArrays) {
  Browser b(url_);
  lamina::SurfaceMesh m;
  m.box_id("b");
  m.box_revision(7);
  m.vertices_mm({0.f, 1.f, 2.f, 3.f, 4.f, 5.f, 6.f, 7.f, 8.5f});
  m.triangles({0, 1, 2});
  ASSERT_TRUE(world_->mesh->publish(m));
  DecodedFrame f;
  ASSERT_TRUE(b.read_until(
      [&](bool binary, const std::string& d) {
        if (!binary) return false;
        f = decode_frame(d);
        return f.header["kind"] == "mesh";
      },
      10s));
  EXPECT_EQ(f.header["box_revision"], 7);
  ASSERT_EQ(f.arrays.size(), 2u);
  std::vector<float> v(9);
  std::memcpy(v.data(), f.arrays[0].bytes.data(), 36);
  EXPECT_EQ(v[8], 8.5f);
  EXPECT_EQ(f.arrays[1].count, 3u);
}

TEST_F(ConsoleComponentTest, RobotTipIsSentInTheImageFrame) {
  Browser b(url_);
  // T_robot_image: image -> robot is a translation by (100, -50, 20) mm and 90 degrees about z.
  lamina::Registration r;
  r.valid(true);
  const double T[16] = {0, -1, 0, 100, 1, 0, 0, -50, 0, 0, 1, 20, 0, 0, 0, 1};
  for (int i = 0; i < 16; ++i) r.T_robot_image().m()[static_cast<std::size_t>(i)] = T[i];
  r.predicted_tre_mm(0.5);
  ASSERT_TRUE(world_->registration->publish(r));
  ASSERT_TRUE(b.read_until(
      [&](bool binary, const std::string& d) {
        return !binary && json::parse(d)["type"] == "registration";
      },
      10s));
  // A point p_image = (10, 20, 30) is at T * p = (100 - 20, -50 + 10, 20 + 30) = (80, -40, 50) mm
  // in R.
  json robot;
  ASSERT_TRUE(b.read_until(
      [&](bool binary, const std::string& d) {
        if (binary) return false;
        const auto j = json::parse(d);
        if (j["type"] == "robot" && j.contains("tip_image_mm")) robot = j;
        return !robot.is_null();
      },
      10s,
      [&] {
        lamina::RobotState s;
        s.tcp_position_m()[0] = 0.080;
        s.tcp_position_m()[1] = -0.040;
        s.tcp_position_m()[2] = 0.050;
        s.tcp_force_n()[2] = 3.0;
        s.connected(true);
        world_->robot->publish(s);
      }));
  EXPECT_NEAR(robot["tip_image_mm"][0].get<double>(), 10.0, 1e-6);
  EXPECT_NEAR(robot["tip_image_mm"][1].get<double>(), 20.0, 1e-6);
  EXPECT_NEAR(robot["tip_image_mm"][2].get<double>(), 30.0, 1e-6);
  EXPECT_NEAR(robot["force_n"].get<double>(), 3.0, 1e-9);
}

}  // namespace
}  // namespace lamina::console
