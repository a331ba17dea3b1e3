// `lamina bench security`: what DDS Security costs the robot's telemetry. RobotState on its real
// topic (lamina/robot/state, telemetry profile: best effort, keep last 1; signed by the
// governance) from a ur5_adapter participant to a safety_monitor participant, plain and secure
// in the same run, alternating rounds (this machine is shared and noisy, so the ratio is the
// figure to read). Latency: one-way, stamped with CLOCK_MONOTONIC at write and read in one
// process, at the robot's rate. Throughput: as fast as the writer can publish for a while.
// Both participants use the loopback profile (shared memory + UDP on 127.0.0.1) with
// intra-process delivery and data-sharing off, so both modes take the same transport path
// that two processes on one PC take (data-sharing would serve plain only: security disables it).
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cstdlib>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <thread>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastrtps/attributes/LibrarySettingsAttributes.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>

#include "lamina/bench/security.hpp"
#include "bench.hpp"
#include "lamina/verbs/common.hpp"
#include "lamina/core/clock.hpp"
#include "lamina/core/percentile.hpp"
#include "raw_endpoint.hpp"
#include "lamina/core/errors.hpp"
#include "lamina/core/host.hpp"
#include "robotPubSubTypes.h"

namespace fdds = eprosima::fastdds::dds;

namespace lamina::bench {

namespace {

constexpr char kTopic[] = "lamina/robot/state";

using RawState = bench::RawEndpoint<lamina::RobotStatePubSubType>;

struct Endpoints {
  std::unique_ptr<core::Host> writer_host, reader_host;
  std::unique_ptr<RawState> writer, reader;  // destroyed before their hosts (declared after)
};

// A participant (through the host, so the security properties are exactly those of `lamina
// run`) with one raw writer or reader on the telemetry topic.
std::unique_ptr<core::Host> participant(int domain, const std::string& role,
                                        const std::optional<std::string>& security_dir) {
  core::HostOptions o;
  o.domain_id = domain;
  o.participant_name = "bench_security_" + role;
  o.heartbeats = false;
  o.data_sharing = false;
  if (security_dir) o.security = core::SecurityOptions{*security_dir, role};
  return std::make_unique<core::Host>(o);
}

Endpoints connect(int domain, const std::optional<std::string>& security_dir) {
  Endpoints e;
  e.writer_host = participant(domain, "ur5_adapter", security_dir);
  e.reader_host = participant(domain, "safety_monitor", security_dir);
  RawState::Options w, r;
  w.write_topic = kTopic;
  w.writer_profile = "telemetry_writer";
  // The deadline is the adapter's business, not this measurement's.
  w.adjust_writer = [](fdds::DataWriterQos& q) {
    q.deadline().period = eprosima::fastrtps::c_TimeInfinite;
    q.data_sharing().off();
  };
  r.read_topic = kTopic;
  r.reader_profile = "telemetry_reader";
  r.adjust_reader = [](fdds::DataReaderQos& q) {
    q.deadline().period = eprosima::fastrtps::c_TimeInfinite;
    q.data_sharing().off();
  };
  e.writer = std::make_unique<RawState>(e.writer_host->participant(), std::move(w));
  e.reader = std::make_unique<RawState>(e.reader_host->participant(), std::move(r));
  if (!e.writer->wait_matched(std::chrono::seconds(20)) ||
      !e.reader->wait_matched(std::chrono::seconds(20))) {
    throw core::DdsError("writer and reader did not match within 20 s");
  }
  return e;
}

// Takes samples until `stop`; latencies (ns) from the stamp written into each sample, for
// sequence numbers above `first_recorded_seq` (the warm-up is not recorded).
struct Receiver {
  uint64_t first_recorded_seq = 0;
  std::vector<int64_t> latencies_ns;
  std::atomic<uint64_t> received{0};
  std::atomic<bool> stop{false};
  std::thread thread;
  void start(RawState& reader, bool record) {
    thread = std::thread([this, &reader, record] {
      lamina::RobotState s;
      fdds::SampleInfo info;
      while (!stop) {
        if (!reader.wait_for_data(std::chrono::milliseconds(50))) continue;
        while (reader.take(s, info)) {
          if (!info.valid_data) continue;
          const int64_t now = core::monotonic_ns();
          if (record && s.header().seq() > first_recorded_seq)
            latencies_ns.push_back(now - s.header().stamp_ns());
          ++received;
        }
      }
    });
  }
  void finish() {
    stop = true;
    thread.join();
  }
};

lamina::RobotState typical_state() {
  lamina::RobotState s;
  s.header().frame_id("R");
  s.header().source("ur5");
  s.robot_mode(7);
  s.safety_mode(1);
  s.connected(true);
  for (int i = 0; i < 6; ++i) s.joint_positions_rad()[i] = 0.1 * i;
  return s;
}

struct ModeResult {
  std::vector<int64_t> latencies_ns;
  uint64_t latency_sent = 0, latency_received = 0;
  double sent_per_s = 0, received_per_s = 0;
};

void measure(Endpoints& e, const SecurityBenchOptions& o, ModeResult& r) {
  lamina::RobotState s = typical_state();
  {  // latency at the robot's rate, after a warm-up of 200 samples
    const int warmup = 200;
    Receiver rx;
    rx.first_recorded_seq = warmup;
    rx.start(*e.reader, true);
    const auto period = std::chrono::nanoseconds(static_cast<int64_t>(1e9 / o.rate_hz));
    auto next = std::chrono::steady_clock::now();
    for (int i = 0; i < warmup + o.samples; ++i) {
      next += period;
      std::this_thread::sleep_until(next);
      s.header().seq(static_cast<uint64_t>(i + 1));
      s.header().stamp_ns(
          core::monotonic_ns());  // one process, one clock: monotonic, not the header's realtime
      e.writer->write(s);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    rx.finish();
    r.latencies_ns.insert(r.latencies_ns.end(), rx.latencies_ns.begin(), rx.latencies_ns.end());
    r.latency_sent += static_cast<uint64_t>(o.samples);
    r.latency_received += rx.latencies_ns.size();
  }
  {  // throughput: back to back
    Receiver rx;
    rx.start(*e.reader, false);
    uint64_t sent = 0;
    const auto t0 = std::chrono::steady_clock::now();
    const auto t_end = t0 + std::chrono::duration<double>(o.throughput_s);
    while (std::chrono::steady_clock::now() < t_end) {
      s.header().stamp_ns(core::monotonic_ns());
      if (e.writer->write(s)) ++sent;
    }
    const double secs =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    rx.finish();
    r.sent_per_s += sent / secs / o.rounds;
    r.received_per_s += rx.received / secs / o.rounds;
  }
}

double percentile_us(const std::vector<int64_t>& latencies_ns, double q) {
  return latencies_ns.empty() ? 0 : core::percentile(latencies_ns, q) / 1e3;
}

int bench_security(const SecurityBenchOptions& o, std::ostream& out, std::ostream& err) {
  const auto env = core::security_from_environment("");
  std::string dir = env ? env->dir : "out/security";
  dir = std::filesystem::absolute(dir).lexically_normal().string();
  // Fails here, before any measurement, with the missing file named.
  core::resolve_security_files({dir, "ur5_adapter"});
  core::resolve_security_files({dir, "safety_monitor"});
  // Fast DDS 2.9 has no factory setter yet: the library settings live in the XML profile manager.
  eprosima::fastrtps::LibrarySettingsAttributes settings;
  settings.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
  eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(settings);
  // Its own domain unless told: a benchmark must not hear a running bench.
  const int domain = o.domain >= 0                  ? o.domain
                     : std::getenv("LAMINA_DOMAIN") ? verbs::resolve_domain(-1)
                                                    : 1 + ::getpid() % 200;

  lamina::RobotStatePubSubType support;
  lamina::RobotState typical = typical_state();
  const uint32_t bytes = support.getSerializedSizeProvider(&typical)();
  print(
      out,
      "bench security: lamina::RobotState (%u bytes serialized) on %s, telemetry profile, loopback "
      "(SHM + UDP), "
      "intra-process and data-sharing off, domain %d\n",
      bytes, kTopic, domain);
  print(out,
        "latency: %d samples at %.0f Hz per round; throughput: %.1f s back to back per round; %d "
        "rounds, plain and "
        "secure alternating; security: %s (ur5_adapter -> safety_monitor; telemetry is signed, not "
        "encrypted)\n",
        o.samples, o.rate_hz, o.throughput_s, o.rounds, dir.c_str());

  ModeResult plain, secure;
  for (int round = 0; round < o.rounds; ++round) {
    for (const bool is_secure : {false, true}) {
      const auto t0 = std::chrono::steady_clock::now();
      Endpoints e = connect(domain, is_secure ? std::optional<std::string>(dir) : std::nullopt);
      // Loading the QoS file must not have turned intra-process delivery back on.
      if (eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings()
              .intraprocess_delivery != eprosima::fastrtps::INTRAPROCESS_OFF) {
        throw core::DdsError(
            "intra-process delivery is on: the measurement would bypass the transports");
      }
      const double match_ms =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      measure(e, o, is_secure ? secure : plain);
      print(out, "  round %d %-6s: matched in %.0f ms\n", round + 1, is_secure ? "secure" : "plain",
            match_ms);
    }
  }

  const auto row = [&](const char* mode, const ModeResult& r) {
    print(out,
          "%-6s  p50 %7.1f us  p90 %7.1f us  p99 %7.1f us  max %8.1f us  received %llu/%llu  "
          "throughput %9.0f samples/s "
          "(%.1f MB/s) of %9.0f written/s\n",
          mode, percentile_us(r.latencies_ns, 0.50), percentile_us(r.latencies_ns, 0.90),
          percentile_us(r.latencies_ns, 0.99), percentile_us(r.latencies_ns, 1.0),
          static_cast<unsigned long long>(r.latency_received),
          static_cast<unsigned long long>(r.latency_sent), r.received_per_s,
          r.received_per_s * bytes / 1e6, r.sent_per_s);
  };
  row("plain", plain);
  row("secure", secure);
  const auto ratio = [](double a, double b) { return b > 0 ? a / b : 0.0; };
  print(out, "secure/plain: latency p50 x%.2f, p99 x%.2f; throughput x%.2f\n",
        ratio(percentile_us(secure.latencies_ns, 0.5), percentile_us(plain.latencies_ns, 0.5)),
        ratio(percentile_us(secure.latencies_ns, 0.99), percentile_us(plain.latencies_ns, 0.99)),
        ratio(secure.received_per_s, plain.received_per_s));
  if (plain.latency_received == 0 || secure.latency_received == 0) {
    print(err, "error: a mode received no sample\n");
    return 1;
  }
  return 0;
}

}  // namespace

int run_bench_security(const SecurityBenchOptions& o, std::ostream& out, std::ostream& err) {
  return bench_security(o, out, err);
}

}  // namespace lamina::bench
