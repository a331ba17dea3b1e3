// Byte transports to an NDI tracker: a serial port through termios (Polaris Vicra/Spectra;
// 8N1, no handshake, 9600 baud after reset) and TCP (Vega, port 8765). Reads wait with
// poll() and a timeout; a closed or failed link throws LinkError so the caller reconnects.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <string>
#include <string_view>

#include "lamina/core/clock.hpp"
#include "lamina/ndi_adapter/protocol.hpp"

namespace lamina::ndi {

// The link is gone (EOF, EIO, hang-up, connection refused): reconnect.
class LinkError : public NdiError {
 public:
  using NdiError::NdiError;
};

// CLOCK_MONOTONIC, shared by all processes of a host (latency stamps).
using core::monotonic_ns;

// The termios speed constant (speed_t) for a baud rate the tracker's serial link supports, or
// 0 (B0) for any other. Shared by the adapter's serial transport and the simulator.
unsigned int termios_speed_or_zero(int baud);

class Transport {
 public:
  virtual ~Transport() = default;
  // Writes every byte or throws LinkError.
  virtual void write_all(std::string_view bytes) = 0;
  // Waits up to `timeout` for bytes; returns how many were read (0 on timeout). LinkError on loss.
  virtual std::size_t read_some(uint8_t* buffer, std::size_t capacity,
                                std::chrono::milliseconds timeout) = 0;
  virtual bool is_serial() const = 0;
  // Serial only (no-ops on TCP).
  virtual void set_baud(int /*baud*/) {}
  virtual void send_break() {}
  virtual void flush_input() {}
  virtual std::string describe() const = 0;
};

// Opens the device at `baud` 8N1 raw, no handshake. Throws LinkError.
std::unique_ptr<Transport> open_serial(const std::string& device, int baud = 9600);
// Connects to host:port (numeric IPv4 or a name). Throws LinkError.
std::unique_ptr<Transport> open_tcp(const std::string& host, int port,
                                    std::chrono::milliseconds timeout);

}  // namespace lamina::ndi
