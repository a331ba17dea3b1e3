// A protocol-faithful NDI tracker simulator (`lamina sim ndi`): the Combined API subset an
// optical tracking host uses (INIT, COMM, VER, APIREV, BEEP, IRATE, PHSR, PHF, PHRQ, PVWR,
// PINIT, PENA, PDIS, PHINF, TSTART, TSTOP, TX, BX), with CRC-checked commands and CRC'd
// replies, over a pseudo-terminal (serial Polaris Vicra/Spectra) or TCP on 127.0.0.1 (Vega).
// Tools come from the ROM images the host loads with PVWR (matched to scene tools by the
// ROM's part number); poses from a JSON scene with noise, rate, occlusions and out-of-volume
// windows; fault knobs corrupt tracking replies (CRC errors, truncation, silence, garbage).
// Behaviour choices the reference leaves open are marked "(inferred)" in README.md.
#pragma once

#include <Eigen/Geometry>

#include <atomic>
#include <cstdint>
#include <functional>
#include <map>
#include <mutex>
#include <optional>
#include <random>
#include <string>
#include <thread>
#include <vector>

namespace lamina::sim::ndi {

struct TimeWindow {
  double start_s = 0;
  double end_s = 0;
  bool contains(double t) const { return t >= start_s && t < end_s; }
};

struct SceneTool {
  // touch_burr: a probe that rests pivoting in its divot (as `pivot`) and, whenever the robot's
  // burr has stood still for settle_s away from where the arm first stood (Device::burr_view),
  // touches the burr's ball square on from the camera's side, with its own per-touch error.
  // robot_mounted: fixed on the robot's base; position_mm / quaternion are its pose in the robot
  // frame R, the camera sees it through Device::robot_base_camera (MISSING without it).
  enum class Motion { Static, Pivot, Circle, TouchBurr, RobotMounted };
  std::string tool_id;
  Motion motion = Motion::Static;
  Eigen::Vector3d position_mm = Eigen::Vector3d(0, 0, -1500);       // static pose / circle centre
  Eigen::Quaterniond orientation = Eigen::Quaterniond::Identity();  // static / mean orientation
  // pivot: the tip (tip_in_tool_mm, in the tool frame) stays on pivot_mm while the tool sweeps
  // a cone of half-angle cone_deg about its mean orientation once per period_s, twisting by
  // up to twist_deg about its own axis.
  Eigen::Vector3d pivot_mm = Eigen::Vector3d(0, 0, -1400);
  Eigen::Vector3d tip_in_tool_mm = Eigen::Vector3d(0, 0, -150);
  double cone_deg = 25;
  double twist_deg = 20;
  double period_s = 6;
  double radius_mm = 30;        // circle
  double settle_s = 0.8;        // touch_burr: the burr still this long, then a touch
  double touch_noise_mm = 0.1;  // touch_burr: 1 sd per tangent axis, fixed per touch
  // touch_burr fault: touch number `off_touch` (1 = the first) lands `off_touch_mm` beside the
  // burr (across its axis): the probe resting on the shank or the drape instead (0: none).
  std::uint64_t off_touch = 0;
  double off_touch_mm = 0;
  double rms_error_mm = 0.12;             // the fit error the device reports for this tool
  std::vector<TimeWindow> hidden;         // occluded (MISSING)
  double dropout_probability = 0;         // per frame, random occlusion
  std::vector<TimeWindow> out_of_volume;  // whole tool outside the characterised volume
  std::vector<TimeWindow> partially_out_of_volume;
  // The scene gave this tool's pose (position_mm, quaternion or pivot_mm). A bench's scene may
  // leave it to the shared world file instead (`lamina sim ndi --world`: markers, divot).
  bool placed = false;
};

struct Scene {
  std::string model = "vicra";  // vicra 20 Hz | spectra 60 Hz | vega 60 Hz
  double rate_hz = 20;
  double noise_mm_rms = 0.25;  // 3D RMS of the position noise (Vicra acceptance: 0.25 mm)
  double rotation_noise_deg = 0.03;
  uint32_t frame_increment = 3;  // frame counter runs at 60 Hz: 60 / rate per frame (inferred)
  uint64_t seed = 1;
  bool has_volume = false;  // characterised volume as a box in the camera frame
  Eigen::Vector3d volume_min_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d volume_max_mm = Eigen::Vector3d::Zero();
  double volume_margin_mm = 20;  // within this of a face: partially out of volume
  std::vector<SceneTool> tools;
};

// Parses the JSON scene format documented in README.md; throws std::runtime_error naming the field.
Scene parse_scene(const std::string& json_text);
Scene load_scene(const std::string& path);
// M_B static, M_R static, M_P pivoting: the laminectomy set-up of METHOD §4.
Scene default_scene();

// The tracker's noise on one marker in one frame: a position error N(0, noise/sqrt 3) per axis,
// then a small rotation N(0, rot/sqrt 3) per axis (radians) applied in the camera frame. Draws
// six normals from `n` with `rng`, position first (the device's per-frame sequence).
Eigen::Isometry3d noisy_pose(const Eigen::Isometry3d& truth, double noise_mm_rms,
                             double rotation_noise_deg, std::mt19937_64& rng,
                             std::normal_distribution<double>& n);

// Noise-free pose of a tool at time t (touch_burr: its pose in the divot).
Eigen::Isometry3d true_pose(const SceneTool& tool, double t_s);

// What the camera sees of the robot's burr now: the world coupling of `lamina sim ndi --world`
// (the verb reads the UR5 simulator's real-time stream; the device only gets this view).
struct BurrView {
  Eigen::Vector3d centre_camera_mm = Eigen::Vector3d::Zero();  // the ball's centre
  Eigen::Vector3d axis_camera = Eigen::Vector3d::UnitZ();      // the bit's axis, unit
  double radius_mm = 1.5;
  double still_s = 0;           // how long the burr has stood still
  bool away_from_home = false;  // more than 20 mm from where the arm stood at first
};

// A probe touching the ball square on, from the side facing the camera (perpendicular to the
// bit's axis), its tip displaced by `touch_error_mm` = (along the axis, across it): the probe's
// tip direction (tip_in_tool_mm) points at the ball's centre.
Eigen::Isometry3d touch_pose(const SceneTool& probe, const BurrView& burr,
                             const Eigen::Vector2d& touch_error_mm);

struct Faults {
  // Probabilities per tracking (TX/BX) reply; setup replies are left intact unless
  // also_setup is set.
  double crc_error = 0;
  double truncate = 0;
  double silence = 0;
  double garbage = 0;
  bool also_setup = false;
};

struct Reply {
  std::string bytes;          // empty: no reply (silence)
  bool tracking = false;      // TX/BX
  uint32_t frame_number = 0;  // tracking replies
  int switch_baud_to = 0;     // COMM: switch after this reply went out at the old rate
};

// The device: commands in, replies out. Thread-compatible (the server calls it from one thread).
class Device {
 public:
  Device(Scene scene, Faults faults = {});
  // One command line without its CR.
  Reply handle(const std::string& line);
  // A serial break: back to 9600 and the reset state; the reply is RESET.
  Reply on_break();
  int baud() const { return baud_; }
  void set_baud(int baud) { baud_ = baud; }
  const Scene& scene() const { return scene_; }
  uint8_t first_handle = 0x0A;
  // Seconds since the device booted (steady clock); replaceable for tests.
  std::function<double()> clock;

  // --- Fault knobs at run time (thread-safe; the scene's windows are fixed at boot):
  // the tool stays MISSING from now on (occluded) until shown again,
  void hide_tool(const std::string& tool_id, bool hidden);
  // or its true position moves by `offset_mm` (camera frame) from now on (the marker bumped).
  void shift_tool(const std::string& tool_id, const Eigen::Vector3d& offset_mm);
  // The robot's burr as the camera sees it (touch_burr tools); none: no robot in view.
  std::function<std::optional<BurrView>()> burr_view;
  // The robot's base in the camera frame (robot_mounted tools); set before serving.
  std::optional<Eigen::Isometry3d> robot_base_camera;
  // Touches so far (touch_burr tools), for the simulator's log.
  std::uint64_t touches() const;

 private:
  struct Handle {
    std::vector<uint8_t> rom = std::vector<uint8_t>(1024, 0);
    bool rom_loaded = false;
    bool initialized = false;
    bool enabled = false;
    bool disabled_after_enable = false;
    int scene_tool = -1;  // index into scene_.tools, -1 when the ROM names no scene tool
    std::string part_number;
    uint8_t main_type = 0;
  };
  struct ToolState {
    bool valid = false;
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    Eigen::Vector3d p_mm = Eigen::Vector3d::Zero();
    double rms_error_mm = 0;
    uint32_t port_status = 0x31;
  };

  // One row of the command table: what a command needs before its handler runs.
  struct Command {
    const char* name;
    bool before_init;   // allowed before INIT (else ERROR10)
    bool setup_only;    // refused while tracking (ERROR0C)
    bool takes_handle;  // params start with a port handle that must exist (ERROR07 / ERROR2B)
    Reply (Device::*run)(const std::string& params, Handle* handle);
  };
  static const std::vector<Command>& commands();

  Reply dispatch(const std::string& name, const std::string& params);
  Reply command_init(const std::string& params, Handle* handle);
  Reply command_comm(const std::string& params, Handle* handle);
  Reply command_ver(const std::string& params, Handle* handle);
  Reply command_apirev(const std::string& params, Handle* handle);
  Reply command_beep(const std::string& params, Handle* handle);
  Reply command_irate(const std::string& params, Handle* handle);
  Reply command_phsr(const std::string& params, Handle* handle);
  Reply command_phrq(const std::string& params, Handle* handle);
  Reply command_phf(const std::string& params, Handle* handle);
  Reply command_pvwr(const std::string& params, Handle* handle);
  Reply command_pinit(const std::string& params, Handle* handle);
  Reply command_pena(const std::string& params, Handle* handle);
  Reply command_pdis(const std::string& params, Handle* handle);
  Reply command_phinf(const std::string& params, Handle* handle);
  Reply command_tstart(const std::string& params, Handle* handle);
  Reply command_tstop(const std::string& params, Handle* handle);
  Reply command_tx(const std::string& params, Handle* handle);
  Reply command_bx(const std::string& params, Handle* handle);
  Reply tracking_command(bool binary, const std::string& params);
  Reply tracking_reply(bool binary, uint16_t option);
  ToolState tool_state(const Handle& h, int64_t frame_index, std::size_t tool_index,
                       bool report_out_of_volume) const;
  void apply_faults(Reply& r);
  int64_t frame_index() const;
  uint32_t frame_number(int64_t index) const;

  Scene scene_;
  struct Override {
    bool hidden = false;
    Eigen::Vector3d offset_mm = Eigen::Vector3d::Zero();
  };
  mutable std::mutex overrides_m_;
  std::map<std::string, Override> overrides_;  // by tool id
  // touch_burr: whether each tool touches now, and the touch count (its error's seed).
  struct Touch {
    bool touching = false;
    std::uint64_t episode = 0;
    Eigen::Vector2d error_mm = Eigen::Vector2d::Zero();
  };
  mutable std::map<std::string, Touch> touch_;  // under overrides_m_
  mutable std::uint64_t touches_ = 0;
  Faults faults_;
  std::mt19937_64 fault_rng_;
  int baud_ = 9600;
  bool initialized_ = false;
  bool tracking_ = false;
  int64_t frame_origin_index_ = 0;  // TSTART:80 resets the frame counter here
  std::map<uint8_t, Handle> handles_;
};

struct ServerOptions {
  bool tcp = false;
  int port = 0;                 // tcp: 0 = ephemeral
  std::string link_path;        // pty: a symlink to the slave, stable across restarts
  bool model_wire_time = true;  // pty: delay each reply by bytes * 10 / baud
  bool detect_break = true;     // pty: a flush of both queues (TIOCPKT) is taken as the break
  bool check_baud = true;       // pty: a client at the wrong baud gets garbage, not replies
};

// Serves one Device over a pseudo-terminal or TCP from its own thread.
class Server {
 public:
  Server(Device& device, ServerOptions options);
  ~Server();
  void start();
  void stop() noexcept;
  // Serial device path (the pty slave, or the link) or "127.0.0.1:<port>".
  std::string endpoint() const;
  std::string pty_path() const { return pty_path_; }
  int port() const { return port_; }
  // Called after a tracking reply went out, with the CLOCK_MONOTONIC time just before the
  // write() that handed its last byte to the kernel (stamping after it can be later than
  // the reader's delivery when this thread is preempted).
  std::function<void(uint32_t frame_number, int64_t last_byte_mono_ns)> on_tracking_reply;
  uint64_t commands() const { return commands_.load(); }

 private:
  void run();
  void process(const std::string& line, int fd);
  void write_reply(int fd, const Reply& r);

  Device& device_;
  ServerOptions options_;
  int master_fd_ = -1;
  int slave_fd_ = -1;
  int listen_fd_ = -1;
  int client_fd_ = -1;
  std::string pty_path_;
  int port_ = 0;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> commands_{0};
  std::string line_;
  std::mt19937_64 rng_{7};
};

}  // namespace lamina::sim::ndi
