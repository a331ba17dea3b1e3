// The process-level host: owns the one DomainParticipant of the process, loads the QoS
// profiles, binds components' ports to DDS entities, drives their lifecycle and publishes a
// Heartbeat for each of them from the component's own thread (so a stuck component goes
// silent and its liveliness lapses).
#pragma once

#include <chrono>
#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "lamina/core/component.hpp"
#include "lamina/core/composition.hpp"
#include "lamina/core/registry.hpp"
#include "lamina/core/security.hpp"

namespace lamina {
class Heartbeat;
}

namespace eprosima::fastdds::dds {
class DomainParticipant;
class DomainParticipantListener;
}  // namespace eprosima::fastdds::dds

namespace lamina::core {

struct HostOptions {
  int domain_id = 0;
  // A participant profile of the QoS file: "loopback" keeps every byte on this machine;
  // "lan" uses the real interfaces (opt-in, for deployments across PCs).
  std::string participant_profile = "loopback";
  std::string qos_file;  // empty: $LAMINA_QOS_FILE, else the shipped qos/lamina.xml
  std::string participant_name = "lamina";
  bool data_sharing =
      true;  // false: every sample goes through the transports (always, unless "loopback")
  bool heartbeats = true;
  // DDS Security (PKI-DH, Access-Permissions, AES-GCM-GMAC) with this role's identity and
  // permissions; nullopt: plain DDS. See security.hpp and security/README.md.
  std::optional<SecurityOptions> security;
  // Unicast discovery to these IPv4 hosts only, no multicast (discovery_peers.hpp); empty:
  // $LAMINA_PEERS, else the profile's own discovery.
  std::vector<std::string> discovery_peers;
  // Listener for discovery tools (`lamina topics`); must outlive the host.
  eprosima::fastdds::dds::DomainParticipantListener* participant_listener = nullptr;
};

// The QoS file used when HostOptions::qos_file is empty.
std::string default_qos_file();

class Host {
 public:
  explicit Host(HostOptions options);
  ~Host();
  Host(const Host&) = delete;
  Host& operator=(const Host&) = delete;

  // The heartbeat writer the host adds to every component it hosts (lamina/system/heartbeat).
  static PortSpec heartbeat_port();

  // Constructs a component through the registry (ports are bound at once).
  Component& add(const ComponentRegistry& registry, const ComponentSpec& spec);
  // Adds every component of a composition (already filtered with --only).
  void add_all(const ComponentRegistry& registry, const CompositionSpec& spec);

  // configure() every component, then reject parameters nobody read. Throws ParameterError.
  void configure_all();
  void start_all();
  // Stops components in reverse order, waits for reliable writers' acknowledgements, then
  // deletes the DDS entities. Idempotent, never throws.
  void stop_all() noexcept;

  // Blocks until request_shutdown() or the timeout; returns the requested exit code
  // (0 on timeout).
  int wait_for_shutdown(std::optional<std::chrono::nanoseconds> timeout = std::nullopt);
  void request_shutdown(int exit_code) noexcept;

  const std::vector<std::unique_ptr<Component>>& components() const { return components_; }
  eprosima::fastdds::dds::DomainParticipant* participant() const;
  PortFactory& ports();
  const HostOptions& options() const { return options_; }

  struct Dds;  // the DDS entities; defined in host.cpp only

 private:
  HostOptions options_;
  std::unique_ptr<Dds> dds_;
  std::vector<std::unique_ptr<Component>> components_;
  std::vector<std::unique_ptr<Output<lamina::Heartbeat>>> heartbeats_;
  std::mutex shutdown_mutex_;
  std::condition_variable shutdown_cv_;
  std::optional<int> shutdown_code_;
  bool stopped_ = false;
};

}  // namespace lamina::core
