#include "ndi_sim.hpp"
#include "lamina/core/clock.hpp"
#include "lamina/ndi_adapter/transport.hpp"

#include <errno.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>
#include <arpa/inet.h>

#include <algorithm>
#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "lamina/ndi_adapter/protocol.hpp"
#include "lamina/ndi_adapter/rom.hpp"

namespace lamina::sim::ndi {

namespace proto = lamina::ndi;
using nlohmann::json;

namespace {

using lamina::core::monotonic_ns;

std::string hex2(unsigned v) { return proto::hex4(static_cast<uint16_t>(v)).substr(2); }
std::string hex8(uint32_t v) {
  return proto::hex4(static_cast<uint16_t>(v >> 16)) + proto::hex4(static_cast<uint16_t>(v));
}

// A reply as the device sends it: text + CRC + CR.
std::string ascii(const std::string& text) { return text + proto::hex4(proto::crc16(text)) + "\r"; }
std::string error_reply(int code) { return ascii("ERROR" + hex2(static_cast<unsigned>(code))); }

// "+12345": sign and `digits` decimal digits of round(value / scale), clamped.
std::string signed_field(double value, double scale, int digits) {
  const double limit = std::pow(10.0, digits) - 1;
  double v = std::round(value / scale);
  v = std::max(-limit, std::min(limit, v));
  char buf[16];
  std::snprintf(buf, sizeof buf, "%c%0*lld", v < 0 ? '-' : '+', digits,
                static_cast<long long>(std::fabs(v)));
  return buf;
}

void put_u16(std::string& s, uint16_t v) {
  s.push_back(static_cast<char>(v & 0xFF));
  s.push_back(static_cast<char>(v >> 8));
}
void put_u32(std::string& s, uint32_t v) {
  for (int i = 0; i < 4; ++i) s.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
void put_f32(std::string& s, double v) {
  const float f = static_cast<float>(v);
  uint32_t u;
  std::memcpy(&u, &f, 4);
  put_u32(s, u);
}

Eigen::Vector3d vec3(const json& j, const char* field) {
  if (!j.is_array() || j.size() != 3)
    throw std::runtime_error(std::string("scene: '") + field + "' must be [x, y, z]");
  return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()};
}

std::vector<TimeWindow> windows(const json& j, const char* field) {
  std::vector<TimeWindow> out;
  if (j.is_null()) return out;
  if (!j.is_array())
    throw std::runtime_error(std::string("scene: '") + field +
                             "' must be a list of [start_s, end_s]");
  for (const auto& w : j) {
    if (!w.is_array() || w.size() != 2)
      throw std::runtime_error(std::string("scene: '") + field + "' entries are [start_s, end_s]");
    out.push_back({w[0].get<double>(), w[1].get<double>()});
  }
  return out;
}

bool in_any(const std::vector<TimeWindow>& ws, double t) {
  for (const auto& w : ws) {
    if (w.contains(t)) return true;
  }
  return false;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Scene

Scene parse_scene(const std::string& text) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw std::runtime_error(std::string("scene: not JSON: ") + e.what());
  }
  try {
    Scene s;
    s.model = j.value("model", "vicra");
    if (s.model == "vicra") {
      s.rate_hz = 20;
    } else if (s.model == "spectra" || s.model == "vega") {
      s.rate_hz = 60;
    } else {
      throw std::runtime_error("scene: 'model' must be vicra, spectra or vega");
    }
    s.rate_hz = j.value("rate_hz", s.rate_hz);
    if (!(s.rate_hz > 0 && s.rate_hz <= 400))
      throw std::runtime_error("scene: 'rate_hz' must be in (0, 400]");
    s.noise_mm_rms = j.value("noise_mm_rms", s.noise_mm_rms);
    s.rotation_noise_deg = j.value("rotation_noise_deg", s.rotation_noise_deg);
    if (s.noise_mm_rms < 0 || s.rotation_noise_deg < 0)
      throw std::runtime_error("scene: noise must be >= 0");
    s.frame_increment = j.value("frame_increment",
                                static_cast<uint32_t>(std::max(1.0, std::round(60.0 / s.rate_hz))));
    s.seed = j.value("seed", s.seed);
    if (j.contains("volume")) {
      s.has_volume = true;
      s.volume_min_mm = vec3(j["volume"].at("min_mm"), "volume.min_mm");
      s.volume_max_mm = vec3(j["volume"].at("max_mm"), "volume.max_mm");
      s.volume_margin_mm = j["volume"].value("margin_mm", s.volume_margin_mm);
    }
    if (!j.contains("tools") || !j["tools"].is_array() || j["tools"].empty()) {
      throw std::runtime_error("scene: 'tools' must be a non-empty list");
    }
    for (const auto& jt : j["tools"]) {
      SceneTool t;
      t.tool_id = jt.at("tool_id").get<std::string>();
      const std::string motion = jt.value("motion", "static");
      if (motion == "static") {
        t.motion = SceneTool::Motion::Static;
      } else if (motion == "pivot") {
        t.motion = SceneTool::Motion::Pivot;
      } else if (motion == "circle") {
        t.motion = SceneTool::Motion::Circle;
      } else if (motion == "touch_burr") {
        t.motion = SceneTool::Motion::TouchBurr;
      } else if (motion == "robot_mounted") {
        t.motion = SceneTool::Motion::RobotMounted;
      } else {
        throw std::runtime_error(
            "scene: tool '" + t.tool_id +
            "': motion must be static, pivot, circle, touch_burr or robot_mounted");
      }
      if (jt.contains("position_mm")) t.position_mm = vec3(jt["position_mm"], "position_mm");
      if (jt.contains("quaternion")) {
        const auto& q = jt["quaternion"];
        if (!q.is_array() || q.size() != 4)
          throw std::runtime_error("scene: 'quaternion' must be [w, x, y, z]");
        t.orientation = Eigen::Quaterniond(q[0].get<double>(), q[1].get<double>(),
                                           q[2].get<double>(), q[3].get<double>())
                            .normalized();
      }
      if (jt.contains("pivot_mm")) t.pivot_mm = vec3(jt["pivot_mm"], "pivot_mm");
      t.placed = jt.contains("position_mm") || jt.contains("quaternion") || jt.contains("pivot_mm");
      if (jt.contains("tip_in_tool_mm"))
        t.tip_in_tool_mm = vec3(jt["tip_in_tool_mm"], "tip_in_tool_mm");
      t.cone_deg = jt.value("cone_deg", t.cone_deg);
      t.twist_deg = jt.value("twist_deg", t.twist_deg);
      t.period_s = jt.value("period_s", t.period_s);
      t.radius_mm = jt.value("radius_mm", t.radius_mm);
      t.settle_s = jt.value("settle_s", t.settle_s);
      t.touch_noise_mm = jt.value("touch_noise_mm", t.touch_noise_mm);
      if (!(t.settle_s >= 0 && t.settle_s <= 60) ||
          !(t.touch_noise_mm >= 0 && t.touch_noise_mm <= 10))
        throw std::runtime_error("scene: tool '" + t.tool_id +
                                 "': settle_s must be 0-60 s and touch_noise_mm 0-10 mm");
      t.rms_error_mm = jt.value("rms_error_mm", t.rms_error_mm);
      t.hidden = windows(jt.value("hidden", json()), "hidden");
      t.dropout_probability = jt.value("dropout_probability", 0.0);
      t.out_of_volume = windows(jt.value("out_of_volume", json()), "out_of_volume");
      t.partially_out_of_volume =
          windows(jt.value("partially_out_of_volume", json()), "partially_out_of_volume");
      if (t.period_s <= 0)
        throw std::runtime_error("scene: tool '" + t.tool_id + "': period_s must be > 0");
      s.tools.push_back(t);
    }
    return s;
  } catch (const json::exception& e) {
    throw std::runtime_error(std::string("scene: ") + e.what());
  }
}

Scene load_scene(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error("scene: cannot open '" + path + "'");
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_scene(ss.str());
}

Scene default_scene() {
  return parse_scene(R"({
    "model": "vicra",
    "tools": [
      {"tool_id": "M_B", "position_mm": [-80, 40, -1450], "quaternion": [0.9659258, 0, 0.2588190, 0]},
      {"tool_id": "M_R", "position_mm": [60, -30, -1380], "quaternion": [0.9238795, 0.3826834, 0, 0]},
      {"tool_id": "M_P", "motion": "pivot", "pivot_mm": [20, 10, -1400], "tip_in_tool_mm": [0, 0, -160],
       "cone_deg": 25, "period_s": 6}
    ]})");
}

Eigen::Isometry3d true_pose(const SceneTool& tool, double t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  const double phase = 2 * M_PI * t / tool.period_s;
  switch (tool.motion) {
    case SceneTool::Motion::Static:
    case SceneTool::Motion::RobotMounted:  // in R; tool_state puts it in the camera frame
      T.linear() = tool.orientation.toRotationMatrix();
      T.translation() = tool.position_mm;
      break;
    case SceneTool::Motion::Circle:
      T.linear() = tool.orientation.toRotationMatrix();
      T.translation() =
          tool.position_mm + tool.radius_mm * Eigen::Vector3d(std::cos(phase), std::sin(phase), 0);
      break;
    case SceneTool::Motion::Pivot:
    case SceneTool::Motion::TouchBurr: {
      const double cone = tool.cone_deg * M_PI / 180;
      const double twist = tool.twist_deg * M_PI / 180 * std::sin(2.3 * phase);
      const Eigen::Matrix3d R =
          tool.orientation.toRotationMatrix() *
          Eigen::AngleAxisd(cone, Eigen::Vector3d(std::cos(phase), std::sin(phase), 0))
              .toRotationMatrix() *
          Eigen::AngleAxisd(twist, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      T.linear() = R;
      T.translation() = tool.pivot_mm - R * tool.tip_in_tool_mm;  // R t_tip + p = pivot
      break;
    }
  }
  return T;
}

Eigen::Isometry3d noisy_pose(const Eigen::Isometry3d& truth, double noise_mm_rms,
                             double rotation_noise_deg, std::mt19937_64& rng,
                             std::normal_distribution<double>& n) {
  const double sigma = noise_mm_rms / std::sqrt(3.0);
  const double rot_sigma = rotation_noise_deg * M_PI / 180 / std::sqrt(3.0);
  const Eigen::Vector3d dp(sigma * n(rng), sigma * n(rng), sigma * n(rng));
  const Eigen::Vector3d dr(rot_sigma * n(rng), rot_sigma * n(rng), rot_sigma * n(rng));
  Eigen::Isometry3d seen = truth;
  if (dr.norm() > 0) seen.linear() = Eigen::AngleAxisd(dr.norm(), dr.normalized()) * truth.linear();
  seen.translation() += dp;
  return seen;
}

Eigen::Isometry3d touch_pose(const SceneTool& probe, const BurrView& burr,
                             const Eigen::Vector2d& touch_error_mm) {
  const Eigen::Vector3d a = burr.axis_camera.normalized();
  // Across the bit's axis, towards the camera (at the origin of its own frame).
  Eigen::Vector3d d = -burr.centre_camera_mm;
  d -= d.dot(a) * a;
  if (d.norm() < 1e-9) d = a.unitOrthogonal();
  d.normalize();
  const Eigen::Vector3d across = d.cross(a);
  const Eigen::Vector3d tip = burr.centre_camera_mm + burr.radius_mm * d + touch_error_mm.x() * a +
                              touch_error_mm.y() * across;
  const Eigen::Vector3d u = probe.tip_in_tool_mm.normalized();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::Quaterniond::FromTwoVectors(u, -d).toRotationMatrix();
  T.translation() = tip - T.linear() * probe.tip_in_tool_mm;
  return T;
}

// ---------------------------------------------------------------------------------------------
// Device

Device::Device(Scene scene, Faults faults)
    : scene_(std::move(scene)), faults_(faults), fault_rng_(scene_.seed * 7919 + 13) {
  const auto boot = std::chrono::steady_clock::now();
  clock = [boot] {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - boot).count();
  };
}

void Device::hide_tool(const std::string& tool_id, bool hidden) {
  std::lock_guard<std::mutex> lock(overrides_m_);
  overrides_[tool_id].hidden = hidden;
}

void Device::shift_tool(const std::string& tool_id, const Eigen::Vector3d& offset_mm) {
  std::lock_guard<std::mutex> lock(overrides_m_);
  overrides_[tool_id].offset_mm += offset_mm;
}

std::uint64_t Device::touches() const {
  std::lock_guard<std::mutex> lock(overrides_m_);
  return touches_;
}

int64_t Device::frame_index() const {
  return static_cast<int64_t>(std::floor(clock() * scene_.rate_hz));
}

uint32_t Device::frame_number(int64_t index) const {
  return static_cast<uint32_t>((index - frame_origin_index_) * scene_.frame_increment);
}

Reply Device::on_break() {
  baud_ = 9600;
  initialized_ = false;
  tracking_ = false;
  handles_.clear();
  Reply r;
  r.bytes = ascii("RESET");
  return r;
}

Reply Device::handle(const std::string& raw) {
  std::string line = raw;
  while (!line.empty() && (line.back() == '\n' || line.front() == '\n')) {
    if (line.back() == '\n')
      line.pop_back();
    else
      line.erase(0, 1);
  }
  std::string name, params;
  const auto colon = line.find(':');
  const auto space = line.find(' ');
  if (colon != std::string::npos && (space == std::string::npos || colon < space)) {
    // CRC form: "NAME:params" + 4 hex CRC over everything before it.
    if (line.size() < colon + 1 + 4) {
      Reply r;
      r.bytes = error_reply(0x04);
      return r;
    }
    const std::string body = line.substr(0, line.size() - 4);
    const std::string crc_text = line.substr(line.size() - 4);
    unsigned crc = 0;
    if (std::sscanf(crc_text.c_str(), "%4x", &crc) != 1 || crc != proto::crc16(body)) {
      Reply r;
      r.bytes = error_reply(0x04);
      return r;
    }
    name = body.substr(0, colon);
    params = body.substr(colon + 1);
  } else if (space != std::string::npos) {
    name = line.substr(0, space);
    params = line.substr(space + 1);
  } else {
    name = line;
  }
  for (auto& c : params)
    c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));  // hex is case-insensitive
  Reply r = dispatch(name, params);
  if (r.tracking || faults_.also_setup) apply_faults(r);
  return r;
}

void Device::apply_faults(Reply& r) {
  std::uniform_real_distribution<double> u(0, 1);
  if (r.bytes.empty()) return;
  if (u(fault_rng_) < faults_.silence) {
    r.bytes.clear();
    return;
  }
  if (u(fault_rng_) < faults_.crc_error) {
    // Flip one bit in the middle of the reply: the CRC no longer matches.
    const std::size_t at = r.bytes.size() / 2;
    r.bytes[at] = static_cast<char>(r.bytes[at] ^ 0x04);
  }
  if (u(fault_rng_) < faults_.truncate) {
    r.bytes.resize(std::uniform_int_distribution<std::size_t>(1, r.bytes.size() - 1)(fault_rng_));
  }
  if (u(fault_rng_) < faults_.garbage) {
    std::string junk;
    const int n = std::uniform_int_distribution<int>(1, 12)(fault_rng_);
    for (int i = 0; i < n; ++i)
      junk.push_back(static_cast<char>(std::uniform_int_distribution<int>(0, 255)(fault_rng_)));
    r.bytes = junk + r.bytes;
  }
}

namespace {
Reply text_reply(const std::string& text) {
  Reply r;
  r.bytes = ascii(text);
  return r;
}
Reply okay() { return text_reply("OKAY"); }
Reply error(int code) {
  Reply r;
  r.bytes = error_reply(code);
  return r;
}
}  // namespace

// Every command the simulator knows, with the state it needs (reference: ndi-protocol.md).
const std::vector<Device::Command>& Device::commands() {
  // name, allowed before INIT, refused while tracking (0x0C), takes a port handle, handler
  static const std::vector<Command> table = {
      {"INIT", true, false, false, &Device::command_init},
      {"COMM", true, true, false, &Device::command_comm},
      {"VER", true, false, false, &Device::command_ver},
      {"APIREV", true, false, false, &Device::command_apirev},
      {"BEEP", true, false, false, &Device::command_beep},
      {"IRATE", false, true, false, &Device::command_irate},
      {"PHSR", false, true, false, &Device::command_phsr},
      {"PHRQ", false, true, false, &Device::command_phrq},
      {"PHF", false, true, true, &Device::command_phf},
      {"PVWR", false, true, true, &Device::command_pvwr},
      {"PINIT", false, true, true, &Device::command_pinit},
      {"PENA", false, true, true, &Device::command_pena},
      {"PDIS", false, true, true, &Device::command_pdis},
      {"PHINF", false, false, true, &Device::command_phinf},
      {"TSTART", false, false, false, &Device::command_tstart},
      {"TSTOP", false, false, false, &Device::command_tstop},
      {"TX", false, false, false, &Device::command_tx},
      {"BX", false, false, false, &Device::command_bx},
  };
  return table;
}

Reply Device::dispatch(const std::string& name, const std::string& p) {
  const auto& table = commands();
  const auto command =
      std::find_if(table.begin(), table.end(), [&](const Command& c) { return name == c.name; });
  if (command == table.end()) return error(0x01);
  if (!initialized_ && !command->before_init) return error(0x10);
  if (tracking_ && command->setup_only) return error(0x0C);
  Handle* h = nullptr;
  if (command->takes_handle) {
    if (p.size() < 2 || !std::isxdigit(static_cast<unsigned char>(p[0])) ||
        !std::isxdigit(static_cast<unsigned char>(p[1])))
      return error(0x07);
    const auto it = handles_.find(static_cast<uint8_t>(std::stoul(p.substr(0, 2), nullptr, 16)));
    if (it == handles_.end()) return error(0x2B);
    h = &it->second;
  }
  return (this->*(command->run))(p, h);
}

Reply Device::command_init(const std::string&, Handle*) {
  initialized_ = true;
  tracking_ = false;
  handles_.clear();
  return okay();
}

Reply Device::command_comm(const std::string& p, Handle*) {
  if (p.size() != 5) return error(0x07);
  const int baud = proto::comm_baud_from_code(p[0]);
  if (baud == 0 || p[1] != '0' || p[2] != '0' || p[3] != '0' || (p[4] != '0' && p[4] != '1'))
    return error(0x06);
  Reply r = okay();
  r.switch_baud_to = baud;  // OKAY goes out at the old rate
  return r;
}

Reply Device::command_ver(const std::string&, Handle*) {
  return text_reply(std::string(scene_.model == "vicra"     ? "Polaris Vicra"
                                : scene_.model == "spectra" ? "Polaris Spectra"
                                                            : "Polaris Vega") +
                    " Control Firmware (Lamina simulator)\nNDI S/N: SIM-00001\nFreeze Tag: Lamina "
                    "NDI simulator Rev 001.000\n(C) Lamina\n");
}

Reply Device::command_apirev(const std::string&, Handle*) {
  return text_reply(scene_.model == "vega" ? "G.003.004" : "G.001.005");
}

Reply Device::command_beep(const std::string&, Handle*) { return text_reply("1"); }

Reply Device::command_irate(const std::string& p, Handle*) {
  static const double rates[] = {20, 30, 60};
  if (p.size() != 1 || p[0] < '0' || p[0] > '2') return error(0x23);
  if (scene_.model == "vicra" && p[0] != '0') return error(0x23);
  scene_.rate_hz = rates[p[0] - '0'];
  scene_.frame_increment = static_cast<uint32_t>(60 / scene_.rate_hz);
  return okay();
}

Reply Device::command_phsr(const std::string& p, Handle*) {
  const std::string filter = p.empty() ? "00" : p;
  if (filter.size() != 2 || filter < "00" || filter > "04") return error(0x23);
  std::string out;
  int n = 0;
  for (const auto& [h, st] : handles_) {
    const bool occupied = st.rom_loaded;
    bool take = false;
    if (filter == "00") take = true;
    if (filter == "01") take = false;  // no wired tools to unplug in a passive set-up (inferred)
    if (filter == "02") take = occupied && !st.initialized;
    if (filter == "03") take = st.initialized && !st.enabled;
    if (filter == "04") take = st.enabled;
    if (!take) continue;
    const unsigned status =
        (occupied ? 0x01 : 0) | (st.initialized ? 0x10 : 0) | (st.enabled ? 0x20 : 0);
    out += hex2(h) + hex2(status >> 8).substr(1) + hex2(status & 0xFF);
    ++n;
  }
  return text_reply(hex2(static_cast<unsigned>(n)) + out);
}

Reply Device::command_phrq(const std::string& p, Handle*) {
  if (p.size() != 14) return error(0x07);
  if (handles_.size() >= 9) return error(0x2D);
  uint8_t h = first_handle;
  while (handles_.count(h)) ++h;
  handles_[h] = Handle{};
  return text_reply(hex2(h));
}

Reply Device::command_phf(const std::string& p, Handle*) {
  handles_.erase(static_cast<uint8_t>(std::stoul(p.substr(0, 2), nullptr, 16)));
  return okay();
}

Reply Device::command_pvwr(const std::string& p, Handle* h) {
  if (p.size() != 2 + 4 + 128) return error(p.size() < 134 ? 0x03 : 0x02);
  const unsigned addr = static_cast<unsigned>(std::stoul(p.substr(2, 4), nullptr, 16));
  if (addr % 64 != 0 || addr + 64 > 1024) return error(0x23);
  for (std::size_t i = 0; i < 64; ++i) {
    const std::string byte = p.substr(6 + 2 * i, 2);
    if (!std::isxdigit(static_cast<unsigned char>(byte[0])) ||
        !std::isxdigit(static_cast<unsigned char>(byte[1])))
      return error(0x07);
    h->rom[addr + i] = static_cast<uint8_t>(std::stoul(byte, nullptr, 16));
  }
  h->rom_loaded = true;
  h->initialized = h->enabled = false;
  return okay();
}

Reply Device::command_pinit(const std::string&, Handle* h) {
  if (!h->rom_loaded) return error(0x0D);
  proto::ToolDefinition def;
  try {
    def = proto::parse_rom_image(
        std::vector<uint8_t>(h->rom.begin(), h->rom.begin() + proto::kRomSize));
  } catch (const std::exception&) {
    return error(0x41);
  }
  h->part_number = def.part_number;
  h->main_type = def.main_type;
  h->scene_tool = -1;
  for (std::size_t i = 0; i < scene_.tools.size(); ++i) {
    if (scene_.tools[i].tool_id == def.part_number) h->scene_tool = static_cast<int>(i);
  }
  h->initialized = true;
  // Two initialised tools with one geometry cannot be told apart (reference §9): WARNING02.
  for (const auto& [other_h, other] : handles_) {
    if (&other != h && other.initialized && other.rom_loaded &&
        std::equal(other.rom.begin() + 72, other.rom.begin() + 312, h->rom.begin() + 72)) {
      return text_reply("WARNING02");
    }
  }
  return okay();
}

Reply Device::command_pena(const std::string& p, Handle* h) {
  if (p.size() != 3) return error(0x07);
  if (p[2] != 'S' && p[2] != 'D' && p[2] != 'B') return error(0x09);
  if (!h->initialized) return error(0x0E);
  h->enabled = true;
  h->disabled_after_enable = false;
  return okay();
}

Reply Device::command_pdis(const std::string&, Handle* h) {
  if (!h->enabled) return error(0x0F);
  h->enabled = false;
  h->disabled_after_enable = true;
  return okay();
}

Reply Device::command_phinf(const std::string&, Handle* h) {
  if (!h->rom_loaded) return text_reply("UNOCCUPIED");
  char manufacturer[13];
  std::snprintf(manufacturer, sizeof manufacturer, "%-12s", "NDI");
  const unsigned status = 0x01 | (h->initialized ? 0x10 : 0) | (h->enabled ? 0x20 : 0);
  return text_reply(hex2(h->main_type) + "000000" + manufacturer + "000" + "00000000" +
                    hex2(status));
}

Reply Device::command_tstart(const std::string& p, Handle*) {
  if (!p.empty() && p != "80") return error(0x23);
  if (p == "80") frame_origin_index_ = frame_index();
  tracking_ = true;
  return okay();
}

Reply Device::command_tstop(const std::string&, Handle*) {
  if (!tracking_) return error(0x0C);
  tracking_ = false;
  return okay();
}

Reply Device::command_tx(const std::string& p, Handle*) { return tracking_command(false, p); }
Reply Device::command_bx(const std::string& p, Handle*) { return tracking_command(true, p); }

Reply Device::tracking_command(bool binary, const std::string& p) {
  if (!tracking_) return error(0x0C);
  const std::string option_text = p.empty() ? "0001" : p;
  unsigned option = 0;
  if (option_text.size() != 4 || std::sscanf(option_text.c_str(), "%4x", &option) != 1)
    return error(0x07);
  return tracking_reply(binary, static_cast<uint16_t>(option));
}

Device::ToolState Device::tool_state(const Handle& h, int64_t index, std::size_t handle_rank,
                                     bool report_oov) const {
  ToolState s;
  s.port_status = 0x31;
  if (h.scene_tool < 0) return s;  // a ROM for a tool that is not in the scene: never seen
  const SceneTool& tool = scene_.tools[static_cast<std::size_t>(h.scene_tool)];
  const double t = static_cast<double>(index) / scene_.rate_hz;
  // Per-frame random numbers: polling the same frame twice returns the same values.
  std::mt19937_64 rng(scene_.seed ^ (static_cast<uint64_t>(index) * 0x9E3779B97F4A7C15ull) ^
                      (static_cast<uint64_t>(h.scene_tool + 1) * 0xC2B2AE3D27D4EB4Full) ^
                      handle_rank);
  std::uniform_real_distribution<double> u(0, 1);
  const bool dropped = u(rng) < tool.dropout_probability;
  Override over;
  {
    std::lock_guard<std::mutex> lock(overrides_m_);
    if (const auto it = overrides_.find(tool.tool_id); it != overrides_.end()) over = it->second;
  }
  if (in_any(tool.hidden, t) || dropped || over.hidden) return s;
  Eigen::Isometry3d T = true_pose(tool, t);
  if (tool.motion == SceneTool::Motion::RobotMounted) {
    if (!robot_base_camera) return s;  // no robot in the world: never seen
    T = *robot_base_camera * T;
  }
  if (tool.motion == SceneTool::Motion::TouchBurr && burr_view) {
    const auto burr = burr_view();
    const bool touching = burr && burr->away_from_home && burr->still_s >= tool.settle_s;
    std::lock_guard<std::mutex> lock(overrides_m_);
    auto& touch = touch_[tool.tool_id];
    if (touching && !touch.touching) {
      // A new touch: its own error, the same for every frame of it.
      ++touch.episode;
      ++touches_;
      std::mt19937_64 trng(scene_.seed * 0x9E3779B97F4A7C15ull + touch.episode * 7919 +
                           static_cast<uint64_t>(h.scene_tool));
      std::normal_distribution<double> tn(0, tool.touch_noise_mm);
      touch.error_mm = Eigen::Vector2d(tn(trng), tn(trng));
      if (tool.off_touch != 0 && touch.episode == tool.off_touch)
        touch.error_mm.y() += tool.off_touch_mm;
    }
    touch.touching = touching;
    if (touching) T = touch_pose(tool, *burr, touch.error_mm);
  }
  T.translation() += over.offset_mm;
  bool out = in_any(tool.out_of_volume, t);
  bool partial = in_any(tool.partially_out_of_volume, t);
  if (scene_.has_volume) {
    const Eigen::Vector3d p = T.translation();
    const bool inside = (p.array() >= scene_.volume_min_mm.array()).all() &&
                        (p.array() <= scene_.volume_max_mm.array()).all();
    const bool deep = (p.array() >= scene_.volume_min_mm.array() + scene_.volume_margin_mm).all() &&
                      (p.array() <= scene_.volume_max_mm.array() - scene_.volume_margin_mm).all();
    out = out || !inside;
    partial = partial || (inside && !deep);
  }
  if (out) s.port_status |= 0x40;
  if (partial && !out) s.port_status |= 0x80;
  // Without reply option 0800 a tool outside the volume is MISSING (flags still set).
  if (out && !report_oov) return s;
  std::normal_distribution<double> n(0, 1);
  const Eigen::Isometry3d seen =
      noisy_pose(T, scene_.noise_mm_rms, scene_.rotation_noise_deg, rng, n);
  Eigen::Quaterniond q(seen.rotation());
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1;
  s.valid = true;
  s.q = q;
  s.p_mm = seen.translation();
  s.rms_error_mm = std::max(0.0, tool.rms_error_mm * (1 + 0.1 * n(rng)));
  return s;
}

Reply Device::tracking_reply(bool binary, uint16_t option) {
  Reply r;
  r.tracking = true;
  const int64_t index = frame_index();
  const uint32_t frame = frame_number(index);
  r.frame_number = frame;
  const bool report_oov = (option & 0x0800) != 0;
  std::vector<std::pair<uint8_t, const Handle*>> reported;
  for (const auto& [h, st] : handles_) {
    if (st.enabled || st.disabled_after_enable) reported.emplace_back(h, &st);
  }
  const uint16_t system_status = 0;
  if (!binary) {
    std::string text = hex2(static_cast<unsigned>(reported.size()));
    for (std::size_t i = 0; i < reported.size(); ++i) {
      const auto& [h, st] = reported[i];
      text += hex2(h);
      if (!st->enabled) {
        text += "DISABLED\n";
        continue;
      }
      const ToolState s = tool_state(*st, index, i, report_oov);
      if (!s.valid) {
        text += "MISSING" + hex8(s.port_status) + hex8(frame) + "\n";
        continue;
      }
      text += signed_field(s.q.w(), 1e-4, 5) + signed_field(s.q.x(), 1e-4, 5) +
              signed_field(s.q.y(), 1e-4, 5) + signed_field(s.q.z(), 1e-4, 5);
      for (int k = 0; k < 3; ++k) text += signed_field(s.p_mm[k], 1e-2, 6);
      text += signed_field(s.rms_error_mm, 1e-4, 5) + hex8(s.port_status) + hex8(frame) + "\n";
    }
    text += proto::hex4(system_status);
    r.bytes = ascii(text);
    return r;
  }
  std::string body;
  body.push_back(static_cast<char>(reported.size()));
  for (std::size_t i = 0; i < reported.size(); ++i) {
    const auto& [h, st] = reported[i];
    body.push_back(static_cast<char>(h));
    if (!st->enabled) {
      body.push_back(0x04);
      continue;
    }
    const ToolState s = tool_state(*st, index, i, report_oov);
    body.push_back(s.valid ? 0x01 : 0x02);
    if (s.valid) {
      put_f32(body, s.q.w());
      put_f32(body, s.q.x());
      put_f32(body, s.q.y());
      put_f32(body, s.q.z());
      for (int k = 0; k < 3; ++k) put_f32(body, s.p_mm[k]);
      put_f32(body, s.rms_error_mm);
    }
    put_u32(body, s.port_status);
    put_u32(body, frame);
  }
  put_u16(body, system_status);
  std::string msg;
  msg.push_back(static_cast<char>(0xC4));
  msg.push_back(static_cast<char>(0xA5));
  put_u16(msg, static_cast<uint16_t>(body.size()));
  put_u16(msg, proto::crc16(msg));
  msg += body;
  put_u16(msg, proto::crc16(body));
  r.bytes = msg;
  return r;
}

// ---------------------------------------------------------------------------------------------
// Server

namespace {
speed_t to_speed(int baud) {
  return static_cast<speed_t>(::lamina::ndi::termios_speed_or_zero(baud));
}
}  // namespace

Server::Server(Device& device, ServerOptions options)
    : device_(device), options_(std::move(options)) {}

Server::~Server() { stop(); }

void Server::start() {
  if (options_.tcp) {
    listen_fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (listen_fd_ < 0)
      throw std::runtime_error(std::string("ndi sim: socket: ") + std::strerror(errno));
    const int one = 1;
    setsockopt(listen_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<uint16_t>(options_.port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::bind(listen_fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 ||
        ::listen(listen_fd_, 4) != 0) {
      const std::string why = std::strerror(errno);
      ::close(listen_fd_);
      listen_fd_ = -1;
      throw std::runtime_error(
          "ndi sim: cannot listen on 127.0.0.1:" + std::to_string(options_.port) + ": " + why);
    }
    socklen_t len = sizeof a;
    getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&a), &len);
    port_ = ntohs(a.sin_port);
  } else {
    master_fd_ = posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
    if (master_fd_ < 0 || grantpt(master_fd_) != 0 || unlockpt(master_fd_) != 0) {
      throw std::runtime_error(std::string("ndi sim: posix_openpt: ") + std::strerror(errno));
    }
    pty_path_ = ptsname(master_fd_);
    // Holding the slave open keeps the master readable while no client is attached, and lets
    // us set raw mode before any client: no echo of our own replies.
    slave_fd_ = ::open(pty_path_.c_str(), O_RDWR | O_NOCTTY | O_CLOEXEC);
    termios t{};
    tcgetattr(slave_fd_, &t);
    cfmakeraw(&t);
    cfsetispeed(&t, B9600);
    cfsetospeed(&t, B9600);
    tcsetattr(slave_fd_, TCSANOW, &t);
    const int one = 1;
    if (options_.detect_break) ioctl(master_fd_, TIOCPKT, &one);
    if (!options_.link_path.empty()) {
      ::unlink(options_.link_path.c_str());
      if (::symlink(pty_path_.c_str(), options_.link_path.c_str()) != 0) {
        throw std::runtime_error("ndi sim: cannot create link '" + options_.link_path +
                                 "': " + std::strerror(errno));
      }
    }
  }
  stop_ = false;
  thread_ = std::thread([this] { run(); });
}

void Server::stop() noexcept {
  stop_ = true;
  if (thread_.joinable()) thread_.join();
  for (int* fd : {&client_fd_, &listen_fd_, &slave_fd_, &master_fd_}) {
    if (*fd >= 0) ::close(*fd);
    *fd = -1;
  }
  if (!options_.tcp && !options_.link_path.empty()) ::unlink(options_.link_path.c_str());
}

std::string Server::endpoint() const {
  if (options_.tcp) return "127.0.0.1:" + std::to_string(port_);
  return options_.link_path.empty() ? pty_path_ : options_.link_path;
}

void Server::write_reply(int fd, const Reply& r) {
  if (r.bytes.empty()) return;
  if (!options_.tcp && options_.model_wire_time) {
    // 10 bits per byte on the wire (8N1).
    const double seconds = static_cast<double>(r.bytes.size()) * 10.0 / device_.baud();
    std::this_thread::sleep_for(std::chrono::duration<double>(seconds));
  }
  std::size_t done = 0;
  int64_t last_write_ns = 0;  // stamped before the write that hands over the last byte
  while (done < r.bytes.size() && !stop_) {
    last_write_ns = monotonic_ns();
    const ssize_t n = ::write(fd, r.bytes.data() + done, r.bytes.size() - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
    } else if (n < 0 && (errno == EAGAIN || errno == EINTR)) {
      pollfd p{fd, POLLOUT, 0};
      ::poll(&p, 1, 20);
    } else {
      return;
    }
  }
  if (r.tracking && on_tracking_reply && done == r.bytes.size())
    on_tracking_reply(r.frame_number, last_write_ns);
}

void Server::process(const std::string& line, int fd) {
  ++commands_;
  if (!options_.tcp && options_.check_baud) {
    termios t{};
    if (tcgetattr(master_fd_, &t) == 0 && cfgetospeed(&t) != to_speed(device_.baud())) {
      // The client talks at another rate: the device sees framing errors and answers noise.
      Reply junk;
      for (int i = 0; i < 6; ++i)
        junk.bytes.push_back(
            static_cast<char>(std::uniform_int_distribution<int>(0x80, 0xFE)(rng_)));
      write_reply(fd, junk);
      return;
    }
  }
  const Reply r = device_.handle(line);
  write_reply(fd, r);
  if (r.switch_baud_to) device_.set_baud(r.switch_baud_to);
}

void Server::run() {
  char buf[2048];
  while (!stop_) {
    int fd = -1;
    if (options_.tcp) {
      pollfd p[2] = {{listen_fd_, POLLIN, 0}, {client_fd_, POLLIN, 0}};
      const int n = ::poll(p, client_fd_ >= 0 ? 2 : 1, 50);
      if (n <= 0) continue;
      if (p[0].revents & POLLIN) {
        const int c = ::accept4(listen_fd_, nullptr, nullptr, SOCK_CLOEXEC);
        if (c >= 0) {
          if (client_fd_ >= 0) ::close(client_fd_);  // one host at a time; the newest wins
          client_fd_ = c;
          const int one = 1;
          setsockopt(c, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
          line_.clear();
        }
        continue;
      }
      if (client_fd_ < 0 || !(p[1].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      const ssize_t got = ::read(client_fd_, buf, sizeof buf);
      if (got <= 0) {
        ::close(client_fd_);
        client_fd_ = -1;
        continue;
      }
      fd = client_fd_;
      for (ssize_t i = 0; i < got; ++i) {
        if (buf[i] == '\r') {
          process(line_, fd);
          line_.clear();
        } else if (line_.size() < 4096) {
          line_.push_back(buf[i]);
        }
      }
    } else {
      pollfd p{master_fd_, POLLIN, 0};
      if (::poll(&p, 1, 50) <= 0) continue;
      const ssize_t got = ::read(master_fd_, buf, sizeof buf);
      if (got <= 0) {
        std::this_thread::sleep_for(std::chrono::milliseconds(20));
        continue;
      }
      fd = master_fd_;
      std::size_t start = 0;
      if (options_.detect_break) {
        // Packet mode: first byte 0 = data; otherwise control flags.
        if (buf[0] != 0) {
          if (buf[0] & TIOCPKT_FLUSHWRITE) {
            // The host flushed both queues: ndicapi and this adapter do that right before a
            // break, which a pty cannot carry (reference §3.4).
            line_.clear();
            const Reply r = device_.on_break();
            write_reply(fd, r);
          }
          continue;
        }
        start = 1;
      }
      for (ssize_t i = static_cast<ssize_t>(start); i < got; ++i) {
        if (buf[i] == '\r') {
          process(line_, fd);
          line_.clear();
        } else if (line_.size() < 4096) {
          line_.push_back(buf[i]);
        }
      }
    }
  }
}

}  // namespace lamina::sim::ndi
