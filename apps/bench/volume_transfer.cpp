// `lamina bench volume-transfer`: a volume moved between two processes by the volume component
// and volume_sink, side by side with a raw Fast DDS writer/reader pair sending the same bytes
// in the same chunks with the same participant and QoS profiles, in one run (ratios, because
// this machine is shared and noisy). Prints every run and the medians.
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <condition_variable>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>
#include <thread>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/flowcontrol/FlowControllerDescriptor.hpp>
#include <nlohmann/json.hpp>

#include "lamina/bench/volume_transfer.hpp"
#include "bench.hpp"
#include "lamina/verbs/common.hpp"
#include "lamina/core/clock.hpp"
#include "lamina/core/errors.hpp"
#include "lamina/core/host.hpp"
#include "lamina/core/child_process.hpp"
#include "raw_endpoint.hpp"
#include "volumePubSubTypes.h"

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace lamina::bench {

namespace {

using core::monotonic_ns;

constexpr char kRawTopic[] = "lamina/bench/raw_chunks";
constexpr char kBulkController[] = "lamina_bulk";  // the host's flow controller of the bulk profile

using RawChunks = bench::RawEndpoint<lamina::VolumeChunkPubSubType>;

// The raw side's participant is the host's (same participant profile, same flow controller),
// with no component on it: only the benchmarks' raw endpoint, with the bulk profile.
std::unique_ptr<core::Host> raw_participant(int domain, const std::string& name) {
  core::HostOptions ho;
  ho.domain_id = domain;
  ho.participant_name = name;
  ho.heartbeats = false;
  return std::make_unique<core::Host>(ho);
}

int raw_send(const VolumeTransferBenchOptions& o) {
  auto host = raw_participant(o.domain, "bench_raw_send");
  RawChunks::Options ro;
  ro.write_topic = kRawTopic;
  ro.writer_profile = "bulk_writer";
  ro.adjust_writer = [](fdds::DataWriterQos& q) {
    q.publish_mode().flow_controller_name = kBulkController;
  };
  RawChunks writer(host->participant(), std::move(ro));
  const uint64_t total = uint64_t{o.dims[0]} * o.dims[1] * o.dims[2] * 2;
  const uint32_t chunk_bytes = static_cast<uint32_t>(o.chunk_mib * (1 << 20)) & ~1u;
  const uint32_t count = static_cast<uint32_t>((total + chunk_bytes - 1) / chunk_bytes);
  std::vector<uint8_t> bytes(total);
  for (size_t i = 0; i < total / 2; ++i)
    reinterpret_cast<int16_t*>(bytes.data())[i] =
        static_cast<int16_t>((i * 2654435761u >> 7) % 3000 - 1000);
  if (!writer.wait_matched(std::chrono::seconds(30))) return 1;
  lamina::VolumeChunk chunk;
  chunk.volume_id("raw");
  chunk.count(count);
  const int64_t first = monotonic_ns();
  for (uint32_t i = 0; i < count; ++i) {
    const uint64_t off = uint64_t{i} * chunk_bytes;
    const uint64_t n = std::min<uint64_t>(chunk_bytes, total - off);
    chunk.index(i);
    chunk.offset_bytes(off);
    chunk.data().assign(bytes.begin() + static_cast<std::ptrdiff_t>(off),
                        bytes.begin() + static_cast<std::ptrdiff_t>(off + n));
    if (!writer.write(chunk)) return 1;
  }
  const int64_t last = monotonic_ns();
  // Stop writing and wait for acknowledgements before anything goes away (Fast DDS 2.9 trap).
  writer.wait_for_acknowledgments(std::chrono::seconds(60));
  std::ofstream(o.out)
      << nlohmann::json{{"first_write_ns", first}, {"last_write_ns", last}, {"bytes", total}}.dump()
      << "\n";
  return 0;
}

// What the raw reader saw, filled on the DDS listener thread.
struct RawReceived {
  std::mutex m;
  std::condition_variable cv;
  int64_t first_ns = 0, last_ns = 0;
  uint64_t bytes = 0;
  uint32_t chunks = 0, expected = 0;
};

int raw_recv(const VolumeTransferBenchOptions& o) {
  auto host = raw_participant(o.domain, "bench_raw_recv");
  RawReceived rx;
  RawChunks::Options ro;
  ro.read_topic = kRawTopic;
  ro.reader_profile = "bulk_reader";
  ro.on_sample = [&rx](const lamina::VolumeChunk& c, const fdds::SampleInfo&) {
    std::lock_guard<std::mutex> lock(rx.m);
    if (rx.first_ns == 0) rx.first_ns = monotonic_ns();
    rx.bytes += c.data().size();
    ++rx.chunks;
    rx.expected = c.count();
    rx.last_ns = monotonic_ns();
    rx.cv.notify_all();
  };
  RawChunks reader(host->participant(), std::move(ro));
  bool ok = false;
  {
    std::unique_lock<std::mutex> lock(rx.m);
    ok = rx.cv.wait_for(lock, std::chrono::seconds(120),
                        [&] { return rx.expected > 0 && rx.chunks >= rx.expected; });
  }
  {
    std::lock_guard<std::mutex> lock(rx.m);
    std::ofstream(o.out) << nlohmann::json{{"ok", ok},
                                           {"first_chunk_ns", rx.first_ns},
                                           {"last_chunk_ns", rx.last_ns},
                                           {"bytes", rx.bytes}}
                                .dump()
                         << "\n";
  }
  // The receiver leaves only after its writer is done (its acknowledgements are in).
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (reader.matched_writers() > 0 && std::chrono::steady_clock::now() < until) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  return ok ? 0 : 1;
}

nlohmann::json read_json(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw core::Error("benchmark child wrote no result to " + path);
  return nlohmann::json::parse(in);
}

struct Measured {
  double stream_mbs;  // (all chunks but the first) / (last chunk - first chunk), at the receiver
  double e2e_mbs;     // all bytes / (last chunk - first write)
  double first_ms;    // first chunk - first write
};

Measured measure(const nlohmann::json& receiver, const nlohmann::json& sender, double mb,
                 double chunk_mb) {
  const auto first_write = sender.at("first_write_ns").get<int64_t>();
  const auto first = receiver.at("first_chunk_ns").get<int64_t>();
  const auto last = receiver.at("last_chunk_ns").get<int64_t>();
  return Measured{(mb - chunk_mb) / ((last - first) / 1e9), mb / ((last - first_write) / 1e9),
                  (first - first_write) / 1e6};
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty()
             ? 0
             : (v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]));
}

int orchestrate(const VolumeTransferBenchOptions& o, std::ostream& out, std::ostream& err) {
  namespace fs = std::filesystem;
  const auto dir = fs::temp_directory_path() / ("lamina-bench-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const int domain =
      verbs::resolve_domain(o.domain) ? verbs::resolve_domain(o.domain) : 1 + ::getpid() % 200;
  const std::string dims = "[" + std::to_string(o.dims[0]) + "," + std::to_string(o.dims[1]) + "," +
                           std::to_string(o.dims[2]) + "]";
  const double mb = double(o.dims[0]) * o.dims[1] * o.dims[2] * 2 / 1e6;
  const std::string composition = std::string(LAMINA_SOURCE_DIR) + "/apps/compositions/volume.yaml";
  const double chunk_mb = o.chunk_mib * 1048576.0 / 1e6;
  std::vector<double> raw_mbs, comp_mbs, raw_e2e, comp_e2e, verify;
  print(out,
        "volume transfer, %u x %u x %u int16 (%.1f MB) in %.2f MiB chunks, two processes, loopback "
        "profile\n",
        o.dims[0], o.dims[1], o.dims[2], mb, o.chunk_mib);
  print(out,
        "stream MB/s: receiver, first to last chunk (the transfer itself); end-to-end MB/s: from "
        "the\n"
        "first write to the last chunk, including the discovery handshake (first chunk after ... "
        "ms)\n");
  print(out, "%-4s %-10s %12s %12s %12s\n", "run", "path", "stream MB/s", "e2e MB/s", "first ms");
  for (int run = 1; run <= o.runs; ++run) {
    // Raw Fast DDS pair.
    {
      const auto rf = (dir / "raw_recv.json").string(), sf = (dir / "raw_send.json").string();
      std::vector<std::string> common = {o.self,
                                         "bench",
                                         "volume-transfer",
                                         "--domain",
                                         std::to_string(domain),
                                         "--dims",
                                         std::to_string(o.dims[0]),
                                         std::to_string(o.dims[1]),
                                         std::to_string(o.dims[2]),
                                         "--chunk-mib",
                                         std::to_string(o.chunk_mib)};
      auto recv_args = common;
      recv_args.insert(recv_args.end(), {"--role", "raw-recv", "--out", rf});
      auto send_args = common;
      send_args.insert(send_args.end(), {"--role", "raw-send", "--out", sf});
      core::ChildProcess recv(recv_args, (dir / "raw_recv.log").string());
      core::ChildProcess send(send_args, (dir / "raw_send.log").string());
      const auto rs = send.wait(std::chrono::seconds(180));
      const auto rr = recv.wait(std::chrono::seconds(60));
      if (rs.value_or(-1) != 0 || rr.value_or(-1) != 0) {
        err << "error: raw pair failed:\n" << send.log() << recv.log();
        return 1;
      }
      const auto r = read_json(rf), s = read_json(sf);
      const auto m = measure(r, s, mb, chunk_mb);
      raw_mbs.push_back(m.stream_mbs);
      raw_e2e.push_back(m.e2e_mbs);
      print(out, "%-4d %-10s %12.1f %12.1f %12.0f\n", run, "raw DDS", m.stream_mbs, m.e2e_mbs,
            m.first_ms);
    }
    // Component pair: volume -> volume_sink, each in its own process.
    {
      const auto sf = (dir / "sink.json").string(), tf = (dir / "volume_timing.json").string();
      std::vector<std::string> base = {
          o.self, "run", composition, "--domain", std::to_string(domain), "--log-level", "warn"};
      auto sink_args = base;
      sink_args.insert(sink_args.end(), {"--only", "sink", "--set", "sink.summary=" + sf});
      auto vol_args = base;
      vol_args.insert(vol_args.end(),
                      {"--only", "volume", "--set", "volume.source=synthetic", "--set",
                       "volume.synthetic_dims=" + dims, "--set", "volume.wait_for_readers=1",
                       "--set", "volume.chunk_mib=" + std::to_string(o.chunk_mib), "--set",
                       "volume.timing_out=" + tf, "--duration", "120"});
      core::ChildProcess sink(sink_args, (dir / "sink.log").string());
      core::ChildProcess vol(vol_args, (dir / "volume.log").string());
      const auto rs = sink.wait(std::chrono::seconds(180));
      vol.terminate();
      vol.wait(std::chrono::seconds(30));
      if (rs.value_or(-1) != 0) {
        err << "error: component pair failed:\n" << sink.log() << vol.log();
        return 1;
      }
      const auto r = read_json(sf), t = read_json(tf);
      const auto m = measure(r, t, mb, chunk_mb);
      const double verify_ms =
          (r.at("verified_ns").get<int64_t>() - r.at("last_chunk_ns").get<int64_t>()) / 1e6;
      comp_mbs.push_back(m.stream_mbs);
      comp_e2e.push_back(m.e2e_mbs);
      verify.push_back(verify_ms);
      print(out, "%-4d %-10s %12.1f %12.1f %12.0f\n", run, "component", m.stream_mbs, m.e2e_mbs,
            m.first_ms);
    }
  }
  const double raw = median(raw_mbs), comp = median(comp_mbs);
  print(out, "median stream: raw DDS %.1f MB/s, component %.1f MB/s, component/raw = %.0f %%\n",
        raw, comp, 100.0 * comp / raw);
  print(
      out,
      "median end-to-end: raw DDS %.1f MB/s, component %.1f MB/s; component assembles and verifies "
      "the "
      "checksum in %.0f ms after the last chunk\n",
      median(raw_e2e), median(comp_e2e), median(verify));
  fs::remove_all(dir);
  return 0;
}

}  // namespace

int run_bench_volume_transfer(const VolumeTransferBenchOptions& o, std::ostream& out,
                              std::ostream& err) {
  VolumeTransferBenchOptions with_self = o;
  with_self.self = core::self_executable();
  if (o.role == "raw-send") return raw_send(with_self);
  if (o.role == "raw-recv") return raw_recv(with_self);
  return orchestrate(with_self, out, err);
}

}  // namespace lamina::bench
