#include "lamina/verbs/sim_ndi.hpp"

#include <pthread.h>
#include <signal.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <optional>
#include <thread>

#include "lamina/core/errors.hpp"
#include "lamina/verbs/common.hpp"
#include "ndi_sim.hpp"
#include "sim_world.hpp"

namespace lamina::verbs {

int run_sim_ndi(const SimNdiOptions& o, std::ostream& out, std::ostream& /*err*/) {
  sigset_t signals = block_stop_signals();
  sigaddset(&signals, SIGUSR1);
  pthread_sigmask(SIG_BLOCK, &signals, nullptr);
  if (!o.usr1_shift.empty() && o.usr1_shift.size() != 4)
    throw core::Error("--usr1-shift-mm takes TOOL DX DY DZ");

  sim::ndi::Scene scene;
  try {
    scene = o.scene.empty() ? sim::ndi::default_scene() : sim::ndi::load_scene(o.scene);
  } catch (const std::exception& e) {
    throw core::Error(e.what());
  }
  if (!o.model.empty()) {
    if (o.model != "vicra" && o.model != "spectra" && o.model != "vega")
      throw core::Error("--model must be vicra, spectra or vega");
    scene.model = o.model;
    scene.rate_hz = o.model == "vicra" ? 20 : 60;
  }
  if (o.rate_hz > 0) scene.rate_hz = o.rate_hz;
  scene.frame_increment = static_cast<uint32_t>(std::max(1.0, std::round(60.0 / scene.rate_hz)));
  if (o.noise_mm >= 0) scene.noise_mm_rms = o.noise_mm;
  if (o.seed) scene.seed = o.seed;
  sim::ndi::Faults faults;
  faults.crc_error = o.crc_error;
  faults.truncate = o.truncate;
  faults.silence = o.silence;
  faults.garbage = o.garbage;
  if (!o.touch_off.empty()) {
    if (o.touch_off.size() != 2 || !(o.touch_off[0] >= 1) || !(std::abs(o.touch_off[1]) <= 50))
      throw core::Error(
          "--touch-off takes K D: touch number K (from 1) lands D mm (|D| <= 50) "
          "beside the burr");
    for (auto& t : scene.tools)
      if (t.motion == sim::ndi::SceneTool::Motion::TouchBurr) {
        t.off_touch = static_cast<std::uint64_t>(o.touch_off[0]);
        t.off_touch_mm = o.touch_off[1];
      }
  }
  if (o.world.empty() != (o.robot_rt_port <= 0))
    throw core::Error(
        "--world and --robot-rt-port go together (the world says where the arm "
        "stands, the port is where its controller streams)");
  if (o.robot_rt_port > 65535) throw core::Error("--robot-rt-port must be 1-65535");
  std::unique_ptr<RobotInView> robot;
  std::optional<SimWorld> world;
  if (!o.world.empty()) {
    world = load_sim_world(o.world);
    place_in_world(*world, scene);
  }
  require_placed(scene);
  if (world)
    robot = std::make_unique<RobotInView>(*world, o.robot_host,
                                          static_cast<std::uint16_t>(o.robot_rt_port));
  sim::ndi::Device device(scene, faults);
  if (world) device.robot_base_camera = world->T_camera_robot;
  if (robot) device.burr_view = [&robot] { return robot->view(); };
  sim::ndi::ServerOptions so;
  so.tcp = o.tcp;
  so.port = o.port;
  so.link_path = o.link;
  so.detect_break = !o.no_break;
  so.model_wire_time = !o.no_wire_time;
  sim::ndi::Server server(device, so);
  try {
    server.start();
  } catch (const core::Error&) {
    throw;
  } catch (const std::exception& e) {
    throw core::RuntimeFailure(e.what());
  }
  if (o.tcp) {
    out << "ndi sim: tcp " << server.endpoint() << std::endl;
  } else {
    out << "ndi sim: serial " << server.pty_path()
        << (o.link.empty() ? "" : " (link " + o.link + ")") << std::endl;
  }
  out << "ndi sim: model " << scene.model << ", " << scene.rate_hz << " Hz, noise "
      << scene.noise_mm_rms << " mm RMS, " << scene.tools.size() << " scene tool(s)" << std::endl;

  std::thread waiter([signals, &device, &o, &out] {
    int sig = 0;
    while (sigwait(&signals, &sig) == 0 && sig == SIGUSR1) {
      if (!o.usr1_hide.empty()) device.hide_tool(o.usr1_hide, true);
      if (o.usr1_shift.size() == 4) {
        device.shift_tool(o.usr1_shift[0],
                          Eigen::Vector3d(std::stod(o.usr1_shift[1]), std::stod(o.usr1_shift[2]),
                                          std::stod(o.usr1_shift[3])));
      }
      out << "ndi sim: SIGUSR1 fault applied" << std::endl;
    }
  });
  if (o.duration_s > 0) {
    waiter.detach();
    std::this_thread::sleep_for(std::chrono::duration<double>(o.duration_s));
  } else {
    waiter.join();
  }
  server.stop();
  out << "ndi sim: " << server.commands() << " command(s) served";
  if (robot)
    out << "; saw " << robot->packets() << " robot packet(s), " << device.touches()
        << " touch(es) on the burr";
  out << std::endl;
  return 0;
}

}  // namespace lamina::verbs
