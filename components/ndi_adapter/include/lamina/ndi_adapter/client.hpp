// The host side of the Combined API: the start-up sequence (INIT with a serial break and
// RESET when needed, COMM to the fast rate, PHSR/PHF, PHRQ + PVWR (ROM in 64-byte chunks),
// PINIT, PENA, TSTART), tracking polls with BX or TX, and TSTOP on shutdown (ClientSession);
// and a polling thread that reconnects a lost link and never reports a stale pose
// (TrackerSession). No DDS here: the glue component maps TrackerSession's callbacks to topics.
#pragma once

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "lamina/ndi_adapter/protocol.hpp"
#include "lamina/ndi_adapter/transport.hpp"

namespace lamina::ndi {

// No valid reply within the timeout.
class TimeoutError : public NdiError {
 public:
  using NdiError::NdiError;
};

struct ToolConfig {
  std::string tool_id;  // "M_B", "M_R", "M_P", ...
  std::string rom;      // a .rom file path, or "builtin:M_P"
};

enum class TrackingMode { BX, TX };

struct ClientOptions {
  std::string transport = "serial";  // serial | tcp
  std::string device;                // serial
  std::string host = "127.0.0.1";    // tcp
  int port = 8765;                   // tcp
  int baud = 115200;                 // serial: the rate COMM switches to (9600 = stay)
  TrackingMode mode = TrackingMode::BX;
  uint16_t reply_option = 0x0801;  // transforms, also out of volume (flagged)
  std::chrono::milliseconds command_timeout{1000};
  std::chrono::milliseconds init_timeout{2000};   // first INIT (Vega: up to 5 s)
  std::chrono::milliseconds reset_timeout{1500};  // wait for RESET after a break
  std::vector<ToolConfig> tools;
};

// One connected device. Every method throws NdiError (LinkError, TimeoutError) on failure.
class ClientSession {
 public:
  using Logger = std::function<void(const std::string&)>;
  ClientSession(std::unique_ptr<Transport> transport, ClientOptions options, Logger log = {});
  ~ClientSession();

  // INIT (break + RESET fallback), COMM, tool loading, TSTART.
  void start();
  // One BX/TX poll; `last_byte_mono_ns` gets the CLOCK_MONOTONIC time of the reply's last byte.
  TrackingReply poll(int64_t* last_byte_mono_ns = nullptr);
  // TSTOP, then COMM back to 9600 (serial), best effort; never throws.
  void stop() noexcept;

  // Sends one command (CRC'd form) and returns its verified reply; ERROR replies throw
  // NdiError with the decoded message.
  ReplyFrame command(const std::string& name, const std::string& params,
                     std::chrono::milliseconds timeout);

  const std::map<uint8_t, std::string>& tool_by_handle() const { return tool_by_handle_; }
  uint64_t crc_errors() const { return extractor_.crc_errors(); }
  uint64_t discarded_bytes() const { return extractor_.discarded_bytes(); }
  Transport& transport() { return *transport_; }

 private:
  ReplyFrame read_reply(std::chrono::milliseconds timeout);
  void drain();
  void initialize();
  void load_tool(const ToolConfig& tool, std::map<uint8_t, uint8_t>& main_type);

  std::unique_ptr<Transport> transport_;
  ClientOptions options_;
  Logger log_;
  ReplyExtractor extractor_;
  std::map<uint8_t, std::string> tool_by_handle_;
  bool tracking_ = false;
};

// Opens the transport the options name (serial at 9600, or TCP).
std::unique_ptr<Transport> open_transport(const ClientOptions& options);

// A tool's state in one frame, after mapping handles to tool ids.
struct ToolSample {
  std::string tool_id;
  uint8_t port_handle = 0;
  HandleRecord record;  // state Missing when the reply did not mention the handle
};

struct TrackerFrameData {
  uint32_t frame_number = 0;
  uint16_t system_status = 0;
  int64_t last_byte_mono_ns = 0;
  std::vector<ToolSample> tools;  // in the configured order
};

struct LinkEvent {
  enum class Kind { Connected, Lost, ConnectFailed };
  Kind kind = Kind::Lost;
  std::string message;
};

struct SessionOptions {
  ClientOptions client;
  double rate_hz = 20;           // the tracker's frame rate
  double polls_per_frame = 2;    // poll faster than the rate, report new frames only
  int failures_before_lost = 3;  // consecutive failed polls -> link lost, reconnect
  std::chrono::milliseconds reconnect_delay{500};
  // SCHED_FIFO priority of the polling thread (0: normal scheduling). Under load a normal
  // thread waits behind every busy process for its turn, and the monitors, which run at
  // SCHED_FIFO, then see the markers go stale.
  int realtime_priority = 0;
};

// Polls on its own thread; callbacks run on that thread and must not throw (they are guarded).
class TrackerSession {
 public:
  using FrameCallback = std::function<void(const TrackerFrameData&)>;
  using LinkCallback = std::function<void(const LinkEvent&)>;
  using Logger = ClientSession::Logger;
  TrackerSession(SessionOptions options, FrameCallback on_frame, LinkCallback on_link,
                 Logger log = {});
  ~TrackerSession();
  void start();
  void stop() noexcept;  // idempotent; sends TSTOP when connected

  uint64_t frames() const { return frames_.load(); }
  uint64_t reconnects() const { return reconnects_.load(); }
  uint64_t failed_polls() const { return failed_polls_.load(); }
  uint64_t crc_errors() const { return crc_errors_.load(); }
  // Empty when the polling thread got the SCHED_FIFO priority asked for (or none was asked);
  // otherwise why not. Set once the thread has started.
  std::string realtime_status() const;

 private:
  void run();
  void sleep_for(std::chrono::nanoseconds d);

  SessionOptions options_;
  FrameCallback on_frame_;
  LinkCallback on_link_;
  Logger log_;
  std::thread thread_;
  mutable std::mutex mutex_;
  std::string realtime_status_ = "polling thread not started";
  std::condition_variable_any wake_;
  std::atomic<bool> stop_{false};
  std::atomic<uint64_t> frames_{0}, reconnects_{0}, failed_polls_{0}, crc_errors_{0};
};

}  // namespace lamina::ndi
