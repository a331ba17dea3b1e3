// The controller's side of RTDE (port 30004) in the simulator: one RtdeSession per connection
// (protocol negotiation, URControl version, output and input recipes, start and pause, the
// client's input packages) and the inputs the controller holds for all of them (speed slider,
// input registers), each input field owned by at most one connection (IN_USE for the others).
// Output packages are encoded on the tick thread from the state the real-time interface sends
// in the same cycle, so both interfaces report the same arm. Layout: lamina/ur5/rtde/rtde.hpp.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "lamina/ur5/rt/rt_packet.hpp"
#include "lamina/ur5/rtde/rtde.hpp"

namespace lamina::sim::ur5 {

// What a controller serves over RTDE; the fault knobs change it at run time.
struct RtdeServerConfig {
  lamina::ur5::rtde::UrcontrolVersion version;
  std::uint16_t max_protocol = 2;  // 1: an older controller (refuses a protocol 2 request)
  double max_frequency_hz = 500;   // 125 on CB3, 500 on e-Series: one package per cycle at most
  // Output fields answered NOT_FOUND although UR documents them (a controller without them).
  std::set<std::string> unavailable_outputs;
};

// The controller's inputs written over RTDE, shared by every connection.
struct RtdeInputs {
  double speed_slider_fraction = 1.0;  // the teach pendant's speed slider, [0, 1]
  std::array<std::int32_t, 48> int_registers{};
  std::array<double, 48> double_registers{};
  std::uint32_t bit_registers_0_31 = 0, bit_registers_32_63 = 0;
  std::uint64_t slider_updates = 0;
  std::map<std::string, std::uint64_t> owner;  // input field -> the session that holds it
};

class RtdeSession {
 public:
  explicit RtdeSession(std::uint64_t id) : id_(id) {}

  // One package from the client; replies are appended to `out`. Throws RtdeError for a package
  // the controller cannot take at all (the caller closes the connection); refusals are replies.
  void handle(const lamina::ur5::rtde::Package& p, const RtdeServerConfig& config,
              RtdeInputs& inputs, std::vector<std::uint8_t>& out);
  // Appends the output packages due in cycle `tick` (started sessions only). `corrupt`: every
  // byte after the recipe id is 0xFF (NaN doubles, -1 integers), the size kept.
  void append_outputs(std::uint64_t tick, const lamina::ur5::rt::RtState& state,
                      const RtdeInputs& inputs, bool corrupt, std::vector<std::uint8_t>& out);
  // The connection closed: its input fields are free again (their values stay).
  void release(RtdeInputs& inputs) const;

  bool started() const { return started_; }
  std::uint16_t protocol() const { return protocol_; }
  std::size_t output_recipes() const { return outputs_.size(); }

  // How a field is read from the cycle's state (resolved once, at setup).
  enum class Source : std::uint8_t;

 private:
  struct Output {
    lamina::ur5::rtde::Recipe recipe;
    std::vector<Source> sources;
    std::vector<int> register_index;               // for output_*_register_N
    std::uint64_t divisor = 1;                     // one package every `divisor` cycles
    std::vector<lamina::ur5::rtde::Value> values;  // reused: no allocation per package
    std::vector<std::uint8_t> bytes;
  };
  struct Input {
    lamina::ur5::rtde::Recipe recipe;
  };
  void setup_outputs(const lamina::ur5::rtde::Package& p, const RtdeServerConfig& config,
                     std::vector<std::uint8_t>& out);
  void setup_inputs(const lamina::ur5::rtde::Package& p, RtdeInputs& inputs,
                    std::vector<std::uint8_t>& out);
  void apply_inputs(const lamina::ur5::rtde::Package& p, RtdeInputs& inputs,
                    std::vector<std::uint8_t>& out);
  void warn(const std::string& text, std::vector<std::uint8_t>& out) const;

  std::uint64_t id_;
  std::uint16_t protocol_ = 1;
  bool started_ = false;
  std::uint8_t next_recipe_id_ = 1;
  std::vector<Output> outputs_;
  std::vector<Input> inputs_;
};

}  // namespace lamina::sim::ur5
