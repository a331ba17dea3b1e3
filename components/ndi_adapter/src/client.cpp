#include "lamina/ndi_adapter/client.hpp"

#include <algorithm>
#include <condition_variable>
#include <thread>
#include <sstream>

#include "lamina/core/realtime.hpp"
#include "lamina/ndi_adapter/rom.hpp"

namespace lamina::ndi {

namespace {
std::string hex2(unsigned v) { return hex4(static_cast<uint16_t>(v)).substr(2); }
}  // namespace

std::unique_ptr<Transport> open_transport(const ClientOptions& o) {
  if (o.transport == "tcp") return open_tcp(o.host, o.port, std::chrono::milliseconds(2000));
  if (o.transport == "serial") return open_serial(o.device, 9600);
  throw NdiError("transport must be serial or tcp, got '" + o.transport + "'");
}

ClientSession::ClientSession(std::unique_ptr<Transport> transport, ClientOptions options,
                             Logger log)
    : transport_(std::move(transport)), options_(std::move(options)), log_(std::move(log)) {
  if (!log_) log_ = [](const std::string&) {};
}

ClientSession::~ClientSession() = default;

void ClientSession::drain() {
  // Late bytes of an earlier, timed-out reply must not be taken for this command's reply.
  uint8_t buf[512];
  while (transport_->read_some(buf, sizeof buf, std::chrono::milliseconds(0)) > 0) {}
  extractor_.clear();
}

ReplyFrame ClientSession::read_reply(std::chrono::milliseconds timeout) {
  const int64_t deadline = monotonic_ns() + static_cast<int64_t>(timeout.count()) * 1'000'000;
  uint8_t buf[1024];
  for (;;) {
    if (auto f = extractor_.next()) return *f;
    const int64_t left_ns = deadline - monotonic_ns();
    if (left_ns <= 0)
      throw TimeoutError(transport_->describe() + ": no valid reply within " +
                         std::to_string(timeout.count()) + " ms");
    const std::size_t n =
        transport_->read_some(buf, sizeof buf, std::chrono::milliseconds(left_ns / 1'000'000 + 1));
    if (n > 0) extractor_.append(buf, n, monotonic_ns());
  }
}

ReplyFrame ClientSession::command(const std::string& name, const std::string& params,
                                  std::chrono::milliseconds timeout) {
  drain();
  transport_->write_all(frame_command(name, params));
  ReplyFrame f = read_reply(timeout);
  if (f.kind == ReplyFrame::Kind::Error) throw NdiError(name + ": " + error_message(f.code));
  return f;
}

void ClientSession::initialize() {
  try {
    const auto f = command("INIT", "", options_.init_timeout);
    if (f.kind == ReplyFrame::Kind::Okay) return;
    log_("INIT answered " + std::string(to_string(f.kind)) + " '" + f.text + "'");
  } catch (const LinkError&) {
    throw;
  } catch (const NdiError& e) {
    if (!transport_->is_serial()) throw;
    log_(std::string("INIT failed (") + e.what() + "); sending a serial break");
  }
  // The device may be left at a high rate by an earlier session: a break resets it to 9600.
  transport_->set_baud(9600);
  transport_->send_break();
  extractor_.clear();
  try {
    const auto f = read_reply(options_.reset_timeout);
    if (f.kind == ReplyFrame::Kind::Reset) log_("device answered RESET after the break");
  } catch (const TimeoutError&) {
    log_("no RESET after the break (a pseudo-terminal cannot carry one); trying INIT anyway");
  }
  const auto f = command("INIT", "", options_.init_timeout);
  if (f.kind != ReplyFrame::Kind::Okay)
    throw NdiError("INIT after break answered '" + f.text + "'");
}

void ClientSession::load_tool(const ToolConfig& tool, std::map<uint8_t, uint8_t>& main_type) {
  const std::vector<uint8_t> rom = load_rom(tool.rom);
  uint8_t type = 0;
  try {
    type = parse_rom_image(rom).main_type;
  } catch (const NdiError& e) {
    log_("tool '" + tool.tool_id + "': ROM header not parsed (" + e.what() +
         "); loading it anyway");
  }
  const auto h = command("PHRQ", "*********1****", options_.command_timeout);
  if (h.kind != ReplyFrame::Kind::Data || h.text.size() != 2)
    throw NdiError("PHRQ answered '" + h.text + "'");
  const uint8_t handle = parse_hex_byte(h.text);
  for (std::size_t addr = 0; addr < rom.size(); addr += 64) {
    std::string params = hex2(handle) + hex4(static_cast<uint16_t>(addr));
    for (std::size_t i = 0; i < 64; ++i) params += hex2(addr + i < rom.size() ? rom[addr + i] : 0);
    try {
      command("PVWR", params, options_.command_timeout);
    } catch (const NdiError& e) {
      throw NdiError("loading ROM '" + tool.rom + "' of tool '" + tool.tool_id + "': " + e.what());
    }
  }
  tool_by_handle_[handle] = tool.tool_id;
  main_type[handle] = type;
  log_("tool '" + tool.tool_id + "' on port handle " + hex2(handle) + " (" +
       std::to_string(rom.size()) + " ROM bytes)");
}

void ClientSession::start() {
  tool_by_handle_.clear();
  tracking_ = false;
  initialize();
  if (transport_->is_serial() && options_.baud != 9600) {
    const char code = comm_baud_code(options_.baud);
    command("COMM", std::string(1, code) + "0000", options_.command_timeout);
    // The device answered at the old rate and switches now; give it time (ndicapi: 100 ms).
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    transport_->set_baud(options_.baud);
    extractor_.clear();
  }
  // Free handles left over from an earlier session.
  const auto stale = command("PHSR", "01", options_.command_timeout);
  for (const auto& info : parse_phsr(stale.text))
    command("PHF", hex2(info.handle), options_.command_timeout);
  std::map<uint8_t, uint8_t> main_type;
  for (const auto& tool : options_.tools) load_tool(tool, main_type);
  const auto to_init = command("PHSR", "02", options_.command_timeout);
  for (const auto& info : parse_phsr(to_init.text)) {
    const auto r = command("PINIT", hex2(info.handle), std::chrono::milliseconds(6000));
    if (r.kind == ReplyFrame::Kind::Warning)
      log_("PINIT " + hex2(info.handle) + ": " + warning_message(r.code));
  }
  const auto to_enable = command("PHSR", "03", options_.command_timeout);
  for (const auto& info : parse_phsr(to_enable.text)) {
    // Static priority for reference markers, dynamic for everything that moves.
    const char mode = main_type[info.handle] == 1 ? 'S' : 'D';
    command("PENA", hex2(info.handle) + mode, options_.command_timeout);
  }
  const auto enabled = parse_phsr(command("PHSR", "04", options_.command_timeout).text);
  if (enabled.size() != options_.tools.size()) {
    throw NdiError(std::to_string(enabled.size()) + " port handles enabled, " +
                   std::to_string(options_.tools.size()) + " tools configured");
  }
  command("TSTART", "", std::chrono::milliseconds(6000));
  tracking_ = true;
}

TrackingReply ClientSession::poll(int64_t* last_byte_mono_ns) {
  const bool bx = options_.mode == TrackingMode::BX;
  const auto f = command(bx ? "BX" : "TX", hex4(options_.reply_option), options_.command_timeout);
  if (last_byte_mono_ns) *last_byte_mono_ns = f.last_byte_mono_ns;
  if (bx) {
    if (f.kind != ReplyFrame::Kind::Binary)
      throw NdiError("BX answered with a text reply '" + f.text + "'");
    return parse_bx(f.binary);
  }
  if (f.kind != ReplyFrame::Kind::Data) throw NdiError("TX answered '" + f.text + "'");
  return parse_tx(f.text);
}

void ClientSession::stop() noexcept {
  try {
    if (tracking_) command("TSTOP", "", options_.command_timeout);
    tracking_ = false;
    if (transport_->is_serial() && options_.baud != 9600) {
      // Good manners (PLUS): the next session's first INIT at 9600 then works without a break.
      command("COMM", "00000", options_.command_timeout);
      transport_->set_baud(9600);
    }
  } catch (const std::exception& e) {
    log_(std::string("stop: ") + e.what());
  }
}

// ---------------------------------------------------------------------------------------------

TrackerSession::TrackerSession(SessionOptions options, FrameCallback on_frame, LinkCallback on_link,
                               Logger log)
    : options_(std::move(options)),
      on_frame_(std::move(on_frame)),
      on_link_(std::move(on_link)),
      log_(std::move(log)) {
  if (!log_) log_ = [](const std::string&) {};
}

TrackerSession::~TrackerSession() { stop(); }

void TrackerSession::start() {
  stop_ = false;
  thread_ = std::thread([this] { run(); });
}

void TrackerSession::stop() noexcept {
  stop_ = true;
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
}

void TrackerSession::sleep_for(std::chrono::nanoseconds d) {
  std::unique_lock<std::mutex> lock(mutex_);
  wake_.wait_for(lock, d, [this] { return stop_.load(); });
}

std::string TrackerSession::realtime_status() const {
  std::lock_guard<std::mutex> lock(mutex_);
  return realtime_status_;
}

void TrackerSession::run() {
  {
    const std::string why = core::try_realtime_priority(options_.realtime_priority);
    std::lock_guard<std::mutex> lock(mutex_);
    realtime_status_ = why;
  }
  auto guarded = [this](auto&& fn) {
    try {
      fn();
    } catch (const std::exception& e) {
      log_(std::string("callback threw: ") + e.what());
    } catch (...) {
      log_("callback threw");
    }
  };
  const auto poll_period = std::chrono::nanoseconds(
      static_cast<int64_t>(1e9 / (options_.rate_hz * std::max(1.0, options_.polls_per_frame))));
  std::unique_ptr<ClientSession> client;
  bool ever_connected = false;
  bool have_frame = false;
  uint32_t last_frame = 0;
  int failures = 0;
  uint64_t crc_base = 0;
  while (!stop_) {
    if (!client) {
      try {
        auto c =
            std::make_unique<ClientSession>(open_transport(options_.client), options_.client, log_);
        c->start();
        client = std::move(c);
        if (ever_connected) ++reconnects_;
        ever_connected = true;
        failures = 0;
        have_frame = false;
        crc_base = 0;
        guarded([&] {
          on_link_(LinkEvent{LinkEvent::Kind::Connected, client->transport().describe()});
        });
      } catch (const std::exception& e) {
        guarded([&] { on_link_(LinkEvent{LinkEvent::Kind::ConnectFailed, e.what()}); });
        sleep_for(options_.reconnect_delay);
        continue;
      }
    }
    const auto t0 = std::chrono::steady_clock::now();
    try {
      TrackerFrameData frame;
      const TrackingReply reply = client->poll(&frame.last_byte_mono_ns);
      failures = 0;
      frame.frame_number = reply.frame_number();
      frame.system_status = reply.system_status;
      if (!have_frame || frame.frame_number != last_frame) {
        have_frame = true;
        last_frame = frame.frame_number;
        for (const auto& [handle, tool_id] : client->tool_by_handle()) {
          ToolSample s;
          s.tool_id = tool_id;
          s.port_handle = handle;
          s.record.handle = handle;
          s.record.state = HandleRecord::State::Missing;
          for (const auto& h : reply.handles) {
            if (h.handle == handle) s.record = h;
          }
          frame.tools.push_back(s);
        }
        // Configured order, not handle order.
        std::vector<ToolSample> ordered;
        for (const auto& t : options_.client.tools) {
          for (const auto& s : frame.tools) {
            if (s.tool_id == t.tool_id) ordered.push_back(s);
          }
        }
        frame.tools = std::move(ordered);
        ++frames_;
        guarded([&] { on_frame_(frame); });
      }
    } catch (const std::exception& e) {
      ++failed_polls_;
      const bool link_gone = dynamic_cast<const LinkError*>(&e) != nullptr;
      if (link_gone || ++failures >= options_.failures_before_lost) {
        guarded([&] { on_link_(LinkEvent{LinkEvent::Kind::Lost, e.what()}); });
        if (!link_gone) client->stop();
        client.reset();
        sleep_for(options_.reconnect_delay);
        continue;
      }
      log_(std::string("poll failed (") + std::to_string(failures) + " in a row): " + e.what());
    }
    if (client) {
      crc_errors_ += client->crc_errors() - crc_base;
      crc_base = client->crc_errors();
    }
    const auto spent = std::chrono::steady_clock::now() - t0;
    if (spent < poll_period) sleep_for(poll_period - spent);
  }
  if (client) client->stop();
}

}  // namespace lamina::ndi
