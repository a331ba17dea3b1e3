// Writes the seed corpora of the fuzz harnesses (fuzz/corpus/<harness>/) from the project's own
// encoders and simulators, so each harness starts from inputs its parser accepts:
//   lamina_fuzz_seeds OUT_DIR REPO_ROOT
// The seeds are committed; scripts/fuzz --make-seeds re-creates them after a format change.
#include "lamina/imaging/bounding_box.hpp"
#include "lamina/imaging/phantom.hpp"
#include "lamina/ndi_adapter/protocol.hpp"
#include "lamina/ndi_adapter/rom.hpp"
#include "lamina/planner/plan_files.hpp"
#include "lamina/ur5/rt/rt_packet.hpp"
#include "lamina/ur5/rtde/rtde.hpp"
#include "lamina/urscript/urscript.hpp"
#include "lamina/volume/volume_io.hpp"
#include "ndi_sim.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using namespace lamina;

namespace {
fs::path out_root;

void seed(const std::string& harness, const std::string& name, const std::string& bytes) {
  const fs::path dir = out_root / harness;
  fs::create_directories(dir);
  std::ofstream(dir / name, std::ios::binary)
      .write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

std::string read(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

// FuzzedDataProvider::ConsumeRandomLengthString reads up to a backslash followed by another
// character; a literal backslash is doubled.
std::string provider_string(const std::string& s) {
  std::string out;
  for (char c : s) {
    out.push_back(c);
    if (c == '\\') out.push_back('\\');
  }
  return out + "\\n";
}

void seed_ur_rt() {
  ur5::rt::RtState s;
  s.time_s = 12.5;
  s.q_actual_rad = {0.1, -1.2, 1.4, -1.7, -1.57, 0.0};
  s.q_target_rad = s.q_actual_rad;
  s.tcp_pose_actual = {0.45, -0.1, 0.12, 0.0, 3.14159, 0.0};
  s.tcp_pose_target = s.tcp_pose_actual;
  s.tcp_force = {1.5, -0.5, 4.0, 0.01, 0.02, 0.0};
  s.robot_mode = ur5::rt::robot_mode::kRunning;
  s.joint_modes = {253, 253, 253, 253, 253, 253};
  s.safety_mode = ur5::rt::safety_mode::kNormal;
  s.speed_scaling = 1.0;
  s.program_state = ur5::rt::program_state::kPlaying;
  s.safety_status = 1;
  std::string stream;
  for (std::size_t size : ur5::rt::kKnownSizes) {
    std::vector<std::uint8_t> bytes;
    ur5::rt::encode(s, size, bytes);
    const std::string packet(bytes.begin(), bytes.end());
    seed("fuzz_ur_rt_packet", "packet_" + std::to_string(size), packet);
    if (size == 1220) stream = packet + packet.substr(0, 100) + packet + packet;
  }
  seed("fuzz_ur_rt_packet", "stream_5_11_with_a_torn_packet", stream);
}

// An RTDE session as a client and a controller exchange it (protocol 2), and a data package.
void seed_rtde() {
  namespace rtde = ur5::rtde;
  const std::vector<std::string> outputs = {"timestamp", "actual_TCP_pose", "robot_mode"};
  std::vector<std::uint8_t> session;
  const auto add = [&session](const std::vector<std::uint8_t>& b) {
    session.insert(session.end(), b.begin(), b.end());
  };
  add(rtde::request_protocol_version(2));
  add(rtde::reply_accepted(rtde::PackageType::kRequestProtocolVersion, true));
  add(rtde::get_urcontrol_version());
  add(rtde::reply_urcontrol_version({5, 11, 0, 0}));
  add(rtde::setup_outputs(2, 500, outputs));
  add(rtde::reply_setup(rtde::PackageType::kSetupOutputs, 2, 1, outputs, true));
  add(rtde::setup_inputs({"speed_slider_mask", "speed_slider_fraction"}));
  add(rtde::start());
  add(rtde::text_message({"speed 40 %", "lamina", 3}));
  seed("fuzz_rtde", "session_v2", std::string(session.begin(), session.end()));
  const rtde::Recipe recipe{
      1, outputs, {rtde::FieldType::kDouble, rtde::FieldType::kVector6d, rtde::FieldType::kInt32}};
  const auto data = rtde::data_package(
      2, recipe,
      {16412.206, std::array<double, 6>{0.45, -0.1, 0.12, 0, 3.14159, 0}, std::int32_t{7}});
  seed("fuzz_rtde", "data_package", std::string(data.begin(), data.end()));
}

void seed_ur_dashboard() {
  seed("fuzz_ur_dashboard_reply", "session",
       "Connected: Universal Robots Dashboard Server\nRobotmode: RUNNING\nSafetymode: "
       "NORMAL\nProgram running: true\n"
       "Stopped\nRobotmode: POWER_OFF\r\nSafetymode: PROTECTIVE_STOP\nProgram running: false\n");
  seed("fuzz_ur_dashboard_reply", "modes",
       "Robotmode: IDLE\nRobotmode: BOOTING\nSafetymode: SAFEGUARD_STOP\nSafetymode: "
       "SYSTEM_EMERGENCY_STOP\n"
       "Safetymode: FAULT\nRobotmode: NO_CONTROLLER\n");
}

void seed_urscript() {
  std::vector<urscript::ScriptWaypoint> wps(3);
  wps[0].tip_robot_mm = {450, -100, 130};
  wps[0].speed_mm_s = 2.0;
  wps[1].tip_robot_mm = {452, -100, 129.5};
  wps[1].speed_mm_s = 1.2;
  wps[1].blend_radius_mm = 0.2;
  wps[2].tip_robot_mm = {454, -100, 129.5};
  wps[2].speed_mm_s = 3.0;
  urscript::ProgramOptions o;
  o.tcp_offset_mm = {0, 0, 180};
  seed("fuzz_urscript", "grinding_program", urscript::generate_program(wps, o));
  seed("fuzz_urscript", "bare_statements",
       "stopl(2.0)\ntextmsg(\"lamina\")\nsleep(0.5)\nset_tcp(p[0,0,0.18,0,0,0])\n");
  seed("fuzz_urscript", "program_then_stop", urscript::generate_program(wps, o) + "stopl(1.2)\r\n");
}

void seed_ndi() {
  namespace sim = lamina::sim::ndi;
  sim::Device device(sim::default_scene());
  device.clock = [] { return 1.25; };
  std::string stream;
  auto send = [&](const std::string& name, const std::string& params) {
    std::string line = ndi::frame_command(name, params);
    line.pop_back();  // the CR
    const std::string reply = device.handle(line).bytes;
    stream += reply;
    return reply;
  };
  send("INIT", "");
  const std::vector<std::uint8_t> rom = ndi::make_rom_image(ndi::builtin_tool("M_B"));
  seed("fuzz_ndi_rom", "M_B", std::string(rom.begin(), rom.end()));
  for (const char* tool : {"M_R", "M_P"}) {
    const auto r = ndi::make_rom_image(ndi::builtin_tool(tool));
    seed("fuzz_ndi_rom", tool, std::string(r.begin(), r.end()));
  }
  for (const char* tool : {"M_B", "M_R"}) {
    const auto image = ndi::make_rom_image(ndi::builtin_tool(tool));
    std::string h = send("PHRQ", "*********1****");
    h = h.substr(0, 2);
    for (std::size_t addr = 0; addr < image.size(); addr += 64) {
      std::string params = h + ndi::hex4(static_cast<std::uint16_t>(addr));
      char hex[3];
      for (std::size_t i = 0; i < 64; ++i) {
        std::snprintf(hex, sizeof hex, "%02X", addr + i < image.size() ? image[addr + i] : 0);
        params += hex;
      }
      send("PVWR", params);
    }
    send("PINIT", h);
    send("PENA", h + "D");
  }
  const std::string phsr = send("PHSR", "00");
  send("TSTART", "");
  const std::string tx = send("TX", "0001");
  const std::string tx_oov = send("TX", "0801");
  const std::string bx = send("BX", "0001");
  const std::string bad = send("NOPE", "");
  seed("fuzz_ndi_reply", "stream_session", std::string(1, '\0') + stream);
  seed("fuzz_ndi_reply", "stream_error", std::string(1, '\0') + bad + tx);
  // The parsers take the reply without its CRC and CR (ASCII) or whole (binary).
  auto strip = [](const std::string& r) { return r.size() >= 5 ? r.substr(0, r.size() - 5) : r; };
  seed("fuzz_ndi_reply", "tx", std::string(1, '\1') + strip(tx));
  seed("fuzz_ndi_reply", "tx_out_of_volume", std::string(1, '\1') + strip(tx_oov));
  seed("fuzz_ndi_reply", "bx", std::string(1, '\2') + bx);
  seed("fuzz_ndi_reply", "phsr", std::string(1, '\3') + strip(phsr));
}

void seed_composition(const fs::path& repo) {
  for (const auto& e : fs::directory_iterator(repo / "apps" / "compositions")) {
    if (e.path().extension() != ".yaml") continue;
    seed("fuzz_composition", e.path().stem().string(),
         provider_string("volume") + provider_string("volume.path=x.nrrd") + read(e.path()));
  }
}

void seed_boxes(const fs::path& repo) {
  const imaging::PhantomModel model{imaging::PhantomOptions{}};
  seed("fuzz_box_json", "phantom_default", imaging::box_to_json(model.default_box()));
  const fs::path example = repo / "docs" / "examples" / "tptbox-L3-box.json";
  if (fs::exists(example)) seed("fuzz_box_json", "tptbox_l3", read(example));
}

void seed_console() {
  // The messages the console's page sends (components/console/web).
  seed(
      "fuzz_console_message", "box",
      R"({"type":"box","edit_id":7,"box_id":"L4-left","bounds_mm":[-10,10,-4,4,-6,6],"T_image_box":[1,0,0,10,0,1,0,20,0,0,1,30,0,0,0,1]})");
  seed("fuzz_console_message", "slice", R"({"type":"slice","axis":"coronal","index":12})");
  seed("fuzz_console_message", "stop", R"({"type":"stop"})");
  seed("fuzz_console_message", "rearm", R"({"type":"rearm"})");
  seed("fuzz_console_message", "execute",
       R"({"type":"execute","plan_hash":"xxh3_128:00112233445566778899aabbccddeeff"})");
}

void seed_plans() {
  planner::Plan p;
  p.plan_hash = "xxh3_128:00112233445566778899aabbccddeeff";
  p.volume_id = "phantom";
  p.box_id = "box";
  p.path.layer_count = 2;
  for (int i = 0; i < 4; ++i) {
    planner::PlannedWaypoint w;
    w.tip_image_mm = {10.0 + i, 20.0, 30.0 - 0.5 * (i / 2)};
    w.layer = static_cast<std::uint32_t>(i / 2);
    w.kind = i == 3 ? planner::WaypointKind::Retract : planner::WaypointKind::Cut;
    w.speed_mm_s = 1.5;
    p.path.waypoints.push_back(w);
  }
  seed("fuzz_plan_json", "plan", std::string(1, '\0') + planner::plan_to_json(p));
  seed(
      "fuzz_plan_json", "registration",
      std::string(1, '\1') +
          R"({"T_robot_image": [[1,0,0,450],[0,1,0,0],[0,0,1,120],[0,0,0,1]], "registration_id": "bench", "valid": true,)"
          R"( "stamp_unix_s": 1765584000.5, "fre_image_tracker_mm": 0.21, "predicted_tre_mm": 0.4})");
}

void seed_volumes() {
  const imaging::Volume v({4, 3, 3}, {0.5, 0.6, 0.7}, {-10, 5, 2}, Eigen::Matrix3d::Identity(),
                          std::int16_t{300});
  const fs::path tmp = fs::temp_directory_path() / ("lamina-seeds-" + std::to_string(::getpid()));
  fs::create_directories(tmp);
  const std::pair<const char*, char> formats[] = {{"v.nrrd", 0}, {"v.nii", 1}, {"v.mha", 3}};
  for (const auto& [name, selector] : formats) {
    volume::save_volume(v, (tmp / name).string());
    seed("fuzz_volume_header", name, std::string(1, selector) + read(tmp / name));
  }
  // .nii.gz: the harness compresses the NIfTI bytes itself.
  seed("fuzz_volume_header", "v.nii.gz", std::string(1, 2) + read(tmp / "v.nii"));
  volume::DicomSeriesWriteOptions o;
  o.series_instance_uid = "2.25.1";
  o.study_instance_uid = "2.25.2";
  volume::save_dicom_series(v, (tmp / "dicom").string(), o);
  std::vector<fs::path> slices;
  for (const auto& e : fs::directory_iterator(tmp / "dicom")) slices.push_back(e.path());
  std::sort(slices.begin(), slices.end());
  // Three slice files: two provider strings, the rest, and the file count (2 -> 3 files) last.
  std::string bytes = provider_string(read(slices.at(0))) + provider_string(read(slices.at(1))) +
                      read(slices.at(2));
  bytes.push_back(2);
  seed("fuzz_volume_dicom", "dicom_3_slices", bytes);
  fs::remove_all(tmp);
}
}  // namespace

int main(int argc, char** argv) {
  if (argc != 3) {
    std::cerr << "usage: lamina_fuzz_seeds OUT_DIR REPO_ROOT\n";
    return 2;
  }
  out_root = argv[1];
  const fs::path repo = argv[2];
  try {
    seed_ur_rt();
    seed_rtde();
    seed_ur_dashboard();
    seed_urscript();
    seed_ndi();
    seed_composition(repo);
    seed_boxes(repo);
    seed_plans();
    seed_console();
    seed_volumes();
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 1;
  }
  std::cout << "seeds written to " << out_root << "\n";
  return 0;
}
