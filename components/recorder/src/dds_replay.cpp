#include "lamina/recorder/dds_replay.hpp"

#include <fnmatch.h>

#include <map>
#include <memory>
#include <thread>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/publisher/qos/DataWriterQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>

#include "lamina/recorder/cdr_codec.hpp"
#include "lamina/core/clock.hpp"
#include "lamina/core/errors.hpp"
#include "lamina/core/host.hpp"
#include "lamina/recorder/recording.hpp"
#include "lamina/types/type_table.hpp"

namespace fdds = eprosima::fastdds::dds;

namespace lamina::recorder {

namespace {

bool matches_any(const std::vector<std::string>& patterns, const std::string& topic) {
  for (const auto& p : patterns) {
    if (::fnmatch(p.c_str(), topic.c_str(), 0) == 0) return true;
  }
  return false;
}

struct TopicWriter {
  const types::TypeEntry* entry = nullptr;
  std::unique_ptr<fdds::TopicDataType> type;
  void* sample = nullptr;
  fdds::DataWriter* writer = nullptr;
  ~TopicWriter() {
    if (sample) entry->delete_sample(sample);
  }
};

// The strictest liveliness and deadline any Lamina reader asks for, so that every reader of
// the topic matches (an offer must be at least as strict as the request).
fdds::DataWriterQos writer_qos(const TopicInfo& t) {
  fdds::DataWriterQos q = fdds::DATAWRITER_QOS_DEFAULT;
  q.reliability().kind =
      t.reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
  q.reliability().max_blocking_time = eprosima::fastrtps::Duration_t(10, 0);
  q.durability().kind =
      t.transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
  q.ownership().kind =
      t.exclusive_ownership ? fdds::EXCLUSIVE_OWNERSHIP_QOS : fdds::SHARED_OWNERSHIP_QOS;
  q.ownership_strength().value = 100;
  q.history().kind = t.transient_local ? fdds::KEEP_ALL_HISTORY_QOS : fdds::KEEP_LAST_HISTORY_QOS;
  q.history().depth = 100;
  q.liveliness().kind = fdds::MANUAL_BY_TOPIC_LIVELINESS_QOS;
  q.liveliness().lease_duration = eprosima::fastrtps::Duration_t(0, 100000000);
  q.liveliness().announcement_period = eprosima::fastrtps::Duration_t(0, 50000000);
  q.deadline().period = eprosima::fastrtps::Duration_t(0, 1000000);
  return q;
}

}  // namespace

ReplayStats replay_on_dds(const ReplayOptions& o) {
  ReplayStats stats;
  RecordingReader reader(o.path);
  core::HostOptions ho;
  ho.domain_id = o.domain_id;
  ho.participant_profile = o.participant_profile;
  ho.participant_name = "lamina:replay";
  ho.heartbeats = false;
  // A replay writes what every component wrote: with DDS Security, the bench's rights.
  ho.security = core::security_from_environment("bench");
  core::Host host(ho);
  fdds::DomainParticipant* participant = host.participant();
  fdds::Publisher* publisher = participant->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  if (!publisher) throw core::DdsError("replay: cannot create a publisher");

  std::map<std::string, std::unique_ptr<TopicWriter>> writers;
  std::vector<std::string> selected;
  for (const auto& t : reader.topics()) {
    if (!o.topics.empty() && !matches_any(o.topics, t.name)) continue;
    if (matches_any(o.exclude, t.name)) continue;
    const auto* entry = types::find_type(t.type_name);
    if (!entry) {
      if (o.log)
        o.log("topic " + t.name + " has type " + t.type_name +
              ", unknown to this build: not replayed");
      continue;
    }
    auto w = std::make_unique<TopicWriter>();
    w->entry = entry;
    w->type.reset(entry->make_type_support());
    w->sample = entry->new_sample();
    fdds::TypeSupport support(entry->make_type_support());
    support.register_type(participant);
    fdds::Topic* topic = participant->create_topic(t.name, t.type_name, fdds::TOPIC_QOS_DEFAULT);
    if (!topic) throw core::DdsError("replay: cannot create topic " + t.name);
    w->writer = publisher->create_datawriter(topic, writer_qos(t));
    if (!w->writer) throw core::DdsError("replay: cannot create a writer on " + t.name);
    selected.push_back(t.name);
    writers[t.name] = std::move(w);
  }
  const std::uint64_t total = reader.count(selected);
  if (o.log)
    o.log("replaying " + std::to_string(total) + " samples on " + std::to_string(selected.size()) +
          " topic(s)");
  std::this_thread::sleep_for(std::chrono::duration<double>(o.start_delay_s));

  std::int64_t first_recorded = 0;
  const std::int64_t start = core::monotonic_ns();
  std::int64_t last_progress = start;
  reader.for_each(selected, [&](const RecordedSample& s) {
    if (first_recorded == 0) first_recorded = s.reception_monotonic_ns;
    if (o.rate > 0) {
      const auto due =
          start + static_cast<std::int64_t>(
                      static_cast<double>(s.reception_monotonic_ns - first_recorded) / o.rate);
      const auto wait = due - core::monotonic_ns();
      if (wait > 0) std::this_thread::sleep_for(std::chrono::nanoseconds(wait));
    }
    auto& w = *writers.at(s.topic);
    if (!from_cdr(*w.type, s.cdr, w.sample)) {
      ++stats.skipped;
      return true;
    }
    w.writer->write(w.sample);
    ++stats.samples;
    const auto now = core::monotonic_ns();
    if (o.progress && now - last_progress > 500000000) {
      last_progress = now;
      o.progress(stats.samples, total);
    }
    return true;
  });
  stats.warning = reader.warning();
  // Reliable samples reach late readers only while the writers live: wait for them.
  for (auto& [name, w] : writers)
    w->writer->wait_for_acknowledgments(eprosima::fastrtps::Duration_t(2, 0));
  if (o.progress) o.progress(stats.samples, total);
  participant->delete_contained_entities();
  return stats;
}

}  // namespace lamina::recorder
