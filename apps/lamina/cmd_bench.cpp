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

#include "commands.hpp"
#include "lamina/core/clock.hpp"
#include "lamina/core/errors.hpp"
#include "lamina/core/host.hpp"
#include "lamina/core/child_process.hpp"
#include "volumePubSubTypes.h"

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

namespace lamina::app {

namespace {

using core::monotonic_ns;

struct BenchOptions {
  std::string role = "orchestrate";
  int domain = -1;
  int runs = 3;
  std::array<uint32_t, 3> dims = {512, 512, 256};
  double chunk_mib = 2.0;
  std::string out;
  std::string self;
};

constexpr char kRawTopic[] = "lamina/bench/raw_chunks";
constexpr char kBulkController[] = "lamina_bulk";

// The raw side builds exactly what the host builds, without the host: same participant
// profile, same bulk profile, same flow controller, same type.
struct RawParticipant {
  fdds::DomainParticipant* participant = nullptr;
  fdds::Topic* topic = nullptr;
  explicit RawParticipant(int domain) {
    auto* factory = fdds::DomainParticipantFactory::get_instance();
    if (factory->load_XML_profiles_file(core::default_qos_file()) != ReturnCode_t::RETCODE_OK) {
      throw core::DdsError("cannot load " + core::default_qos_file());
    }
    fdds::DomainParticipantQos pqos;
    factory->get_participant_qos_from_profile("loopback", pqos);
    auto fc = std::make_shared<eprosima::fastdds::rtps::FlowControllerDescriptor>();
    fc->name = kBulkController;
    fc->max_bytes_per_period = 0;
    fc->period_ms = 100;
    pqos.flow_controllers().push_back(fc);
    participant = factory->create_participant(static_cast<fdds::DomainId_t>(domain), pqos);
    if (!participant) throw core::DdsError("cannot create participant");
    fdds::TypeSupport type(new lamina::VolumeChunkPubSubType());
    type.register_type(participant);
    topic = participant->create_topic(kRawTopic, type.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  }
  ~RawParticipant() {
    participant->delete_contained_entities();
    fdds::DomainParticipantFactory::get_instance()->delete_participant(participant);
  }
};

int raw_send(const BenchOptions& o) {
  RawParticipant p(o.domain);
  auto* pub = p.participant->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  fdds::DataWriterQos qos;
  pub->get_datawriter_qos_from_profile("bulk_writer", qos);
  qos.publish_mode().flow_controller_name = kBulkController;
  auto* writer = pub->create_datawriter(p.topic, qos);
  const uint64_t total = uint64_t{o.dims[0]} * o.dims[1] * o.dims[2] * 2;
  const uint32_t chunk_bytes = static_cast<uint32_t>(o.chunk_mib * (1 << 20)) & ~1u;
  const uint32_t count = static_cast<uint32_t>((total + chunk_bytes - 1) / chunk_bytes);
  std::vector<uint8_t> bytes(total);
  for (size_t i = 0; i < total / 2; ++i)
    reinterpret_cast<int16_t*>(bytes.data())[i] =
        static_cast<int16_t>((i * 2654435761u >> 7) % 3000 - 1000);
  fdds::PublicationMatchedStatus st;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  do {
    writer->get_publication_matched_status(st);
    if (st.current_count > 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  } while (std::chrono::steady_clock::now() < until);
  if (st.current_count == 0) return 1;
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
    if (!writer->write(&chunk)) return 1;
  }
  const int64_t last = monotonic_ns();
  // Stop writing and wait for acknowledgements before anything goes away (Fast DDS 2.9 trap).
  writer->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(60, 0));
  std::ofstream(o.out)
      << nlohmann::json{{"first_write_ns", first}, {"last_write_ns", last}, {"bytes", total}}.dump()
      << "\n";
  return 0;
}

class RawReceiver : public fdds::DataReaderListener {
 public:
  void on_data_available(fdds::DataReader* reader) override {
    fdds::SampleInfo info;
    while (reader->take_next_sample(&sample_, &info) == ReturnCode_t::RETCODE_OK) {
      if (!info.valid_data) continue;
      std::lock_guard<std::mutex> lock(m_);
      if (first_ns == 0) first_ns = monotonic_ns();
      bytes += sample_.data().size();
      ++chunks;
      expected = sample_.count();
      last_ns = monotonic_ns();
      cv_.notify_all();
    }
  }
  bool wait_all(std::chrono::seconds timeout) {
    std::unique_lock<std::mutex> lock(m_);
    return cv_.wait_for(lock, timeout, [&] { return expected > 0 && chunks >= expected; });
  }
  int64_t first_ns = 0, last_ns = 0;
  uint64_t bytes = 0;
  uint32_t chunks = 0, expected = 0;

 private:
  lamina::VolumeChunk sample_;
  std::mutex m_;
  std::condition_variable cv_;
};

int raw_recv(const BenchOptions& o) {
  RawParticipant p(o.domain);
  auto* sub = p.participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  fdds::DataReaderQos qos;
  sub->get_datareader_qos_from_profile("bulk_reader", qos);
  RawReceiver listener;
  auto* reader = sub->create_datareader(p.topic, qos, &listener);
  const bool ok = listener.wait_all(std::chrono::seconds(120));
  std::ofstream(o.out) << nlohmann::json{{"ok", ok},
                                         {"first_chunk_ns", listener.first_ns},
                                         {"last_chunk_ns", listener.last_ns},
                                         {"bytes", listener.bytes}}
                              .dump()
                       << "\n";
  // The receiver leaves only after its writer is done (its acknowledgements are in).
  fdds::SubscriptionMatchedStatus st;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  do {
    reader->get_subscription_matched_status(st);
    if (st.current_count == 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  } while (std::chrono::steady_clock::now() < until);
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

int orchestrate(const BenchOptions& o) {
  namespace fs = std::filesystem;
  const auto dir = fs::temp_directory_path() / ("lamina-bench-" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const int domain = resolve_domain(o.domain) ? resolve_domain(o.domain) : 1 + ::getpid() % 200;
  const std::string dims = "[" + std::to_string(o.dims[0]) + "," + std::to_string(o.dims[1]) + "," +
                           std::to_string(o.dims[2]) + "]";
  const double mb = double(o.dims[0]) * o.dims[1] * o.dims[2] * 2 / 1e6;
  const std::string composition = std::string(LAMINA_SOURCE_DIR) + "/apps/compositions/volume.yaml";
  const double chunk_mb = o.chunk_mib * 1048576.0 / 1e6;
  std::vector<double> raw_mbs, comp_mbs, raw_e2e, comp_e2e, verify;
  std::printf(
      "volume transfer, %u x %u x %u int16 (%.1f MB) in %.2f MiB chunks, two processes, loopback "
      "profile\n",
      o.dims[0], o.dims[1], o.dims[2], mb, o.chunk_mib);
  std::printf(
      "stream MB/s: receiver, first to last chunk (the transfer itself); end-to-end MB/s: from "
      "the\n"
      "first write to the last chunk, including the discovery handshake (first chunk after ... "
      "ms)\n");
  std::printf("%-4s %-10s %12s %12s %12s\n", "run", "path", "stream MB/s", "e2e MB/s", "first ms");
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
        std::cerr << "error: raw pair failed:\n" << send.log() << recv.log();
        return 1;
      }
      const auto r = read_json(rf), s = read_json(sf);
      const auto m = measure(r, s, mb, chunk_mb);
      raw_mbs.push_back(m.stream_mbs);
      raw_e2e.push_back(m.e2e_mbs);
      std::printf("%-4d %-10s %12.1f %12.1f %12.0f\n", run, "raw DDS", m.stream_mbs, m.e2e_mbs,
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
        std::cerr << "error: component pair failed:\n" << sink.log() << vol.log();
        return 1;
      }
      const auto r = read_json(sf), t = read_json(tf);
      const auto m = measure(r, t, mb, chunk_mb);
      const double verify_ms =
          (r.at("verified_ns").get<int64_t>() - r.at("last_chunk_ns").get<int64_t>()) / 1e6;
      comp_mbs.push_back(m.stream_mbs);
      comp_e2e.push_back(m.e2e_mbs);
      verify.push_back(verify_ms);
      std::printf("%-4d %-10s %12.1f %12.1f %12.0f\n", run, "component", m.stream_mbs, m.e2e_mbs,
                  m.first_ms);
    }
  }
  const double raw = median(raw_mbs), comp = median(comp_mbs);
  std::printf("median stream: raw DDS %.1f MB/s, component %.1f MB/s, component/raw = %.0f %%\n",
              raw, comp, 100.0 * comp / raw);
  std::printf(
      "median end-to-end: raw DDS %.1f MB/s, component %.1f MB/s; component assembles and verifies "
      "the "
      "checksum in %.0f ms after the last chunk\n",
      median(raw_e2e), median(comp_e2e), median(verify));
  fs::remove_all(dir);
  return 0;
}

}  // namespace

void add_bench_command(CLI::App& app, Action& action) {
  auto* bench = app.add_subcommand("bench", "Benchmarks that print what they measured");
  bench->require_subcommand(1);
  auto o = std::make_shared<BenchOptions>();
  auto* vt = bench->add_subcommand("volume-transfer",
                                   "volume between two processes: component vs raw Fast DDS");
  vt->add_option("--runs", o->runs, "runs of each path")->check(CLI::Range(1, 50));
  vt->add_option("--dims", o->dims, "volume size in voxels (int16)");
  vt->add_option("--chunk-mib", o->chunk_mib, "chunk size in MiB");
  vt->add_option("--domain", o->domain, "DDS domain id")->check(CLI::Range(0, 232));
  vt->add_option("--role", o->role, "internal: orchestrate | raw-send | raw-recv");
  vt->add_option("--out", o->out, "internal: result file of a child role");
  vt->callback([&action, o] {
    action = [o] {
      o->self = core::self_executable();
      if (o->role == "raw-send") return raw_send(*o);
      if (o->role == "raw-recv") return raw_recv(*o);
      return orchestrate(*o);
    };
  });
}

}  // namespace lamina::app
