#include "lamina/recorder/offline_replay.hpp"

#include <algorithm>
#include <map>
#include <memory>

#include "lamina/recorder/cdr_codec.hpp"
#include "lamina/core/clock.hpp"
#include "lamina/core/component.hpp"
#include "lamina/core/errors.hpp"
#include "lamina/recorder/recording.hpp"

namespace lamina::recorder {

namespace {

using Clock = core::Executor::Clock;

Clock::time_point at(std::int64_t monotonic_ns) {
  return Clock::time_point(std::chrono::nanoseconds(monotonic_ns));
}

// The "network" of a replay: readers by topic; writers hand their samples to them.
class OfflinePorts : public core::PortFactory {
 public:
  struct Reader {
    std::string topic;
    core::TypeSupportFactory make_type;
    std::unique_ptr<eprosima::fastdds::dds::TopicDataType> type;
    core::Executor* executor = nullptr;
    core::DeliverFn deliver;
  };

  class OfflineReader : public core::ErasedReader {
   public:
    int32_t matched_writers() const override { return 1; }
  };

  class OfflineWriter : public core::ErasedWriter {
   public:
    OfflineWriter(OfflinePorts& ports, core::PortSpec spec, core::TypeSupportFactory make_type,
                  std::string writer)
        : ports_(ports), spec_(std::move(spec)), type_(make_type()), writer_(std::move(writer)) {}
    bool write(void* sample) override {
      auto cdr = to_cdr(*type_, sample);
      if (cdr.empty()) return false;
      ports_.publish(spec_.topic, spec_.type_name, writer_, std::move(cdr));
      return true;
    }
    int32_t matched_readers() const override {
      return std::max<int32_t>(1, ports_.reader_count(spec_.topic));
    }
    bool wait_for_acknowledgments(std::chrono::nanoseconds) override { return true; }

   private:
    OfflinePorts& ports_;
    core::PortSpec spec_;
    std::unique_ptr<eprosima::fastdds::dds::TopicDataType> type_;
    std::string writer_;
  };

  explicit OfflinePorts(std::vector<OfflineOutput>& outputs) : outputs_(outputs) {}

  // The component being constructed: its writers are named after it.
  void constructing(const std::string& name) { constructing_ = name; }

  std::unique_ptr<core::ErasedWriter> create_writer(const core::PortSpec& spec,
                                                    core::TypeSupportFactory make_type,
                                                    core::Executor&, core::OutputEvents) override {
    written_topics_.push_back(spec.topic);
    return std::make_unique<OfflineWriter>(*this, spec, std::move(make_type), constructing_);
  }

  std::unique_ptr<core::ErasedReader> create_reader(const core::PortSpec& spec,
                                                    core::TypeSupportFactory make_type,
                                                    core::Executor& executor,
                                                    core::DeliverFn deliver,
                                                    core::InputEvents) override {
    auto r = std::make_unique<Reader>();
    r->topic = spec.topic;
    r->type.reset(make_type());
    r->make_type = std::move(make_type);
    r->executor = &executor;
    r->deliver = std::move(deliver);
    readers_.push_back(std::move(r));
    return std::make_unique<OfflineReader>();
  }

  // Posts a copy of the sample (decoded from its bytes, as a DDS reader would get it) to
  // every reader of the topic.
  void deliver(const std::string& topic, const std::vector<std::uint8_t>& cdr,
               const core::SampleMeta& meta) {
    for (auto& r : readers_) {
      if (r->topic != topic) continue;
      std::shared_ptr<void> sample(r->type->createData(),
                                   [t = r->type.get()](void* p) { t->deleteData(p); });
      if (!from_cdr(*r->type, cdr, sample.get())) continue;
      r->executor->post([deliver = r->deliver, sample, meta] { deliver(sample.get(), meta); });
    }
  }

  void publish(const std::string& topic, const std::string& type_name, const std::string& writer,
               std::vector<std::uint8_t> cdr) {
    const std::int64_t now = core::monotonic_ns();
    core::SampleMeta meta;
    meta.source_timestamp_ns = core::realtime_ns();
    meta.reception_timestamp_ns = meta.source_timestamp_ns;
    meta.writer_guid = "replay:" + writer;
    meta.writer_sequence = ++sequence_[topic + "|" + writer];
    deliver(topic, cdr, meta);
    outputs_.push_back({topic, type_name, writer, now, std::move(cdr)});
  }

  int32_t reader_count(const std::string& topic) const {
    return static_cast<int32_t>(std::count_if(readers_.begin(), readers_.end(),
                                              [&](const auto& r) { return r->topic == topic; }));
  }
  std::vector<std::string> read_topics() const {
    std::vector<std::string> t;
    for (const auto& r : readers_) {
      if (std::find(t.begin(), t.end(), r->topic) == t.end()) t.push_back(r->topic);
    }
    return t;
  }
  const std::vector<std::string>& written_topics() const { return written_topics_; }

 private:
  std::vector<OfflineOutput>& outputs_;
  std::vector<std::unique_ptr<Reader>> readers_;
  std::vector<std::string> written_topics_;
  std::map<std::string, std::uint64_t> sequence_;
  std::string constructing_;
};

// Which output topics were recorded with which QoS, for the output recording.
TopicInfo info_for(const std::string& topic, const RecordingReader& in,
                   const std::string& type_name) {
  if (const TopicInfo* t = in.topic(topic)) return *t;
  TopicInfo t;
  t.name = topic;
  t.type_name = type_name;
  t.reliable = true;
  return t;
}

}  // namespace

bool replayable_type(const std::string& type) {
  return type == "planner" || type == "safety_monitor" || type == "roi" || type == "sampler" ||
         type == "registration";
}

OfflineReplayResult replay_through_components(const OfflineReplayOptions& o,
                                              const core::ComponentRegistry& registry,
                                              const std::vector<core::ComponentSpec>& specs) {
  OfflineReplayResult result;
  RecordingReader in(o.recording);
  for (const auto& s : specs) {
    if (!replayable_type(s.type)) {
      throw core::CompositionError("component '" + s.name + "' (" + s.type +
                                   ") cannot be re-run from a recording: it drives a device "
                                   "(re-run roi, sampler, registration, planner, "
                                   "safety_monitor)");
    }
  }
  // The recording's first arrival is time zero of the replay, on both clocks.
  std::int64_t first_mono = 0, first_real = 0;
  in.for_each({}, [&](const RecordedSample& s) {
    first_mono = s.reception_monotonic_ns;
    first_real = s.reception_realtime_ns;
    return false;
  });
  core::VirtualClock clock;
  clock.monotonic_ns = first_mono;
  clock.realtime_ns = first_real;
  std::int64_t real_offset =
      first_real - first_mono;  // realtime = monotonic + offset, re-anchored at each sample
  auto set_time = [&](std::int64_t mono) {
    clock.monotonic_ns = mono;
    clock.realtime_ns = mono + real_offset;
  };
  core::install_virtual_clock(&clock);
  struct Uninstall {
    ~Uninstall() { core::install_virtual_clock(nullptr); }
  } uninstall;

  OfflinePorts ports(result.outputs);
  std::vector<std::unique_ptr<core::Component>> components;
  for (const auto& s : specs) {
    core::ComponentContext ctx;
    ctx.name = s.name;
    ctx.type = s.type;
    YAML::Node params = YAML::Clone(s.params);
    if (!params || !params.IsMap()) params = YAML::Node(YAML::NodeType::Map);
    if (s.type == "safety_monitor") {
      // A replay never reaches for the arm, and needs no real-time thread.
      params["dashboard_host"] = "";
      params["realtime_priority"] = 0;
    }
    ctx.params = core::Parameters(params, "component '" + s.name + "' (" + s.type + ")");
    ctx.ports = &ports;
    ports.constructing(s.name);
    components.push_back(registry.create(s.type, std::move(ctx)));
  }
  for (auto& c : components) c->configure();
  for (auto& c : components) {
    c->executor().set_manual(true);
    c->start();
  }

  // Inputs: what the components read and none of them writes (those they make anew).
  for (const auto& t : ports.read_topics()) {
    const auto& w = ports.written_topics();
    if (std::find(w.begin(), w.end(), t) == w.end() && in.topic(t))
      result.input_topics.push_back(t);
  }

  // Runs every component's due work at `now`, until all are idle (a sample one of them writes
  // is posted to the others at the same instant).
  auto settle = [&](std::int64_t now) {
    for (int round = 0; round < 100; ++round) {
      const std::size_t before = result.outputs.size();
      for (auto& c : components) c->executor().run_until(at(now));
      if (result.outputs.size() == before) break;
    }
  };
  // Advances virtual time to `until`, firing the timers in time order on the way.
  auto advance = [&](std::int64_t until) {
    while (true) {
      auto next = Clock::time_point::max();
      for (auto& c : components) next = std::min(next, c->executor().next_deadline());
      if (next == Clock::time_point::max() || next > at(until)) break;
      const std::int64_t t =
          std::chrono::duration_cast<std::chrono::nanoseconds>(next.time_since_epoch()).count();
      set_time(t);
      settle(t);
    }
    set_time(until);
  };

  set_time(first_mono);
  settle(first_mono);
  const std::uint64_t total = in.count(result.input_topics);
  std::int64_t last = first_mono;
  in.for_each(result.input_topics, [&](const RecordedSample& s) {
    advance(s.reception_monotonic_ns);
    real_offset = s.reception_realtime_ns - s.reception_monotonic_ns;
    set_time(s.reception_monotonic_ns);
    core::SampleMeta meta;
    meta.source_timestamp_ns = s.source_timestamp_ns;
    meta.reception_timestamp_ns = s.reception_realtime_ns;
    meta.writer_guid = s.writer_guid;
    meta.writer_sequence = s.writer_sequence;
    ports.deliver(s.topic, s.cdr, meta);
    settle(s.reception_monotonic_ns);
    last = s.reception_monotonic_ns;
    ++result.samples_in;
    if (o.progress && result.samples_in % 5000 == 0) o.progress(result.samples_in, total);
    return true;
  });
  advance(last + static_cast<std::int64_t>(o.tail_s * 1e9));
  settle(last + static_cast<std::int64_t>(o.tail_s * 1e9));
  if (o.progress) o.progress(result.samples_in, total);
  result.warning = in.warning();
  for (auto& c : components) c->stop();
  components.clear();

  if (!o.output.empty()) {
    RecordingWriter out(o.output);
    out.set_meta("replay_of", o.recording);
    for (const auto& x : result.outputs) {
      out.add_topic(info_for(x.topic, in, x.type_name));
      RecordedSample s;
      s.topic = x.topic;
      s.writer_guid = "replay:" + x.writer;
      s.reception_monotonic_ns = x.time_monotonic_ns;
      s.reception_realtime_ns = x.time_monotonic_ns + real_offset;
      s.source_timestamp_ns = s.reception_realtime_ns;
      s.cdr = x.cdr;
      out.add(s);
    }
    out.commit();
  }
  return result;
}

}  // namespace lamina::recorder
