#include "lamina/recorder/dds_recorder.hpp"

#include <fnmatch.h>

#include <atomic>
#include <condition_variable>
#include <deque>
#include <map>
#include <mutex>
#include <set>
#include <sstream>
#include <thread>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/DataReaderListener.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/rtps/builtin/data/WriterProxyData.h>

#include "lamina/recorder/cdr_codec.hpp"
#include "lamina/core/clock.hpp"
#include "lamina/core/errors.hpp"
#include "lamina/core/host.hpp"
#include "lamina/recorder/recording.hpp"
#include "lamina/types/type_table.hpp"

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;
using eprosima::fastrtps::types::ReturnCode_t;

namespace lamina::recorder {

namespace {

std::string guid_text(const rtps::GUID_t& g) {
  std::ostringstream os;
  os << g;
  return os.str();
}

}  // namespace

struct DdsRecorder::Impl : public fdds::DomainParticipantListener {
  // One reader per recorded topic; takes on the DDS thread and queues the bytes.
  struct TopicReader : public fdds::DataReaderListener {
    Impl* owner = nullptr;
    std::string topic;
    const types::TypeEntry* entry = nullptr;
    std::unique_ptr<fdds::TopicDataType> type;  // for serialization (the participant keeps its own)
    void* sample = nullptr;
    fdds::DataReader* reader = nullptr;
    ~TopicReader() override {
      if (sample) entry->delete_sample(sample);
    }
    void on_data_available(fdds::DataReader* r) override {
      fdds::SampleInfo info;
      while (r->take_next_sample(sample, &info) == ReturnCode_t::RETCODE_OK) {
        if (!info.valid_data) continue;
        RecordedSample s;
        s.reception_monotonic_ns = core::monotonic_ns();
        s.reception_realtime_ns = core::realtime_ns();
        s.topic = topic;
        s.writer_guid = guid_text(info.sample_identity.writer_guid());
        s.writer_sequence = info.sample_identity.sequence_number().to64long();
        s.source_timestamp_ns =
            static_cast<std::int64_t>(info.source_timestamp.seconds()) * 1000000000 +
            info.source_timestamp.nanosec();
        s.cdr = to_cdr(*type, sample);
        owner->enqueue(std::move(s));
      }
    }
  };

  RecorderOptions options;
  std::unique_ptr<RecordingWriter> writer;
  std::unique_ptr<core::Host> host;
  fdds::Subscriber* subscriber = nullptr;
  std::mutex mutex;
  std::condition_variable wake;
  std::deque<RecordedSample> queue;
  std::deque<TopicInfo> discovered;  // writers' topics not yet given a reader
  std::map<std::string, std::unique_ptr<TopicReader>> readers;  // by topic
  std::set<std::string> known;                                  // topics tried (worker thread)
  std::thread worker;
  std::atomic<bool> stopping{false};
  std::mutex stats_mutex;
  RecorderStats stats;

  void log(const std::string& line) {
    if (options.log) options.log(line);
  }

  bool wanted(const std::string& topic) const {
    if (options.topics.empty()) return true;
    for (const auto& p : options.topics) {
      if (::fnmatch(p.c_str(), topic.c_str(), 0) == 0) return true;
    }
    return false;
  }

  void enqueue(RecordedSample&& s) {
    {
      std::lock_guard<std::mutex> lock(mutex);
      queue.push_back(std::move(s));
    }
    wake.notify_one();
  }

  void on_publisher_discovery(fdds::DomainParticipant*, rtps::WriterDiscoveryInfo&& info) override {
    if (info.status != rtps::WriterDiscoveryInfo::DISCOVERED_WRITER) return;
    const std::string topic = info.info.topicName().to_string();
    const std::string type = info.info.typeName().to_string();
    if (!wanted(topic) || !types::find_type(type)) return;
    TopicInfo t;
    t.name = topic;
    t.type_name = type;
    t.reliable = info.info.m_qos.m_reliability.kind == fdds::RELIABLE_RELIABILITY_QOS;
    t.transient_local = info.info.m_qos.m_durability.kind != fdds::VOLATILE_DURABILITY_QOS;
    t.exclusive_ownership = info.info.m_qos.m_ownership.kind == fdds::EXCLUSIVE_OWNERSHIP_QOS;
    {
      std::lock_guard<std::mutex> lock(mutex);
      discovered.push_back(t);
    }
    wake.notify_one();
  }

  // On the worker thread: entities are never created inside a DDS callback.
  void make_reader(const TopicInfo& t) {
    if (!known.insert(t.name).second) {
      // Another writer on a known topic: the reader made for the first matches it, since every
      // writer of a Lamina topic uses the topic's one profile.
      return;
    }
    const auto* entry = types::find_type(t.type_name);
    auto r = std::make_unique<TopicReader>();
    r->owner = this;
    r->topic = t.name;
    r->entry = entry;
    r->type.reset(entry->make_type_support());
    r->sample = entry->new_sample();
    fdds::TypeSupport support(entry->make_type_support());
    support.register_type(host->participant());
    fdds::Topic* topic =
        host->participant()->create_topic(t.name, t.type_name, fdds::TOPIC_QOS_DEFAULT);
    if (!topic) {
      log("cannot record topic " + t.name + " (" + t.type_name + "): topic not created");
      return;
    }
    fdds::DataReaderQos qos = fdds::DATAREADER_QOS_DEFAULT;
    qos.reliability().kind =
        t.reliable ? fdds::RELIABLE_RELIABILITY_QOS : fdds::BEST_EFFORT_RELIABILITY_QOS;
    qos.durability().kind =
        t.transient_local ? fdds::TRANSIENT_LOCAL_DURABILITY_QOS : fdds::VOLATILE_DURABILITY_QOS;
    qos.ownership().kind =
        t.exclusive_ownership ? fdds::EXCLUSIVE_OWNERSHIP_QOS : fdds::SHARED_OWNERSHIP_QOS;
    // Nothing accepted is dropped: keep all (a volume's chunks arrive in a burst).
    qos.history().kind = fdds::KEEP_ALL_HISTORY_QOS;
    r->reader = subscriber->create_datareader(topic, qos, r.get());
    if (!r->reader) {
      log("cannot record topic " + t.name + ": reader not created");
      return;
    }
    writer->add_topic(t);
    {
      std::lock_guard<std::mutex> lock(stats_mutex);
      ++stats.topics;
    }
    log("recording " + t.name + " (" + t.type_name + (t.reliable ? ", reliable" : ", best effort") +
        (t.transient_local ? ", latched" : "") + (t.exclusive_ownership ? ", exclusive" : "") +
        ")");
    readers[t.name] = std::move(r);
  }

  void run() {
    std::unique_lock<std::mutex> lock(mutex);
    while (true) {
      wake.wait_for(lock, std::chrono::milliseconds(options.commit_period_ms / 2 + 1),
                    [&] { return stopping.load() || !queue.empty() || !discovered.empty(); });
      std::deque<TopicInfo> d;
      d.swap(discovered);
      std::deque<RecordedSample> q;
      q.swap(queue);
      const bool stop_now = stopping.load();
      lock.unlock();
      if (!stop_now) {
        for (const auto& t : d) make_reader(t);
      }
      store(q);
      writer->maybe_commit(core::monotonic_ns());
      lock.lock();
      if (stop_now) break;
    }
    lock.unlock();
    // No more samples after the readers are gone; what they had delivered is stored.
    for (auto& [name, r] : readers) {
      if (r->reader) subscriber->delete_datareader(r->reader);
      r->reader = nullptr;
    }
    lock.lock();
    std::deque<RecordedSample> rest;
    rest.swap(queue);
    lock.unlock();
    store(rest);
    writer->commit();
  }

  void store(const std::deque<RecordedSample>& q) {
    for (const auto& s : q) {
      bool ok = !s.cdr.empty();
      if (ok) {
        try {
          writer->add(s);
        } catch (const RecordingError& e) {
          ok = false;
          log(e.what());
        }
      }
      std::lock_guard<std::mutex> lock(stats_mutex);
      if (ok) {
        ++stats.samples;
        stats.bytes += s.cdr.size();
      } else {
        ++stats.dropped;
      }
    }
  }
};

DdsRecorder::DdsRecorder(RecorderOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->options = std::move(options);
  impl_->writer =
      std::make_unique<RecordingWriter>(impl_->options.path, impl_->options.commit_period_ms);
  impl_->writer->set_meta("domain_id", std::to_string(impl_->options.domain_id));
  impl_->writer->set_meta("participant_profile", impl_->options.participant_profile);
  impl_->writer->set_meta("started_realtime_ns", std::to_string(core::realtime_ns()));
  impl_->writer->commit();
  core::HostOptions ho;
  ho.domain_id = impl_->options.domain_id;
  ho.participant_profile = impl_->options.participant_profile;
  ho.participant_name = "lamina:recorder";
  ho.heartbeats = false;
  ho.security = core::security_from_environment("recorder");
  ho.participant_listener = impl_.get();
  impl_->host = std::make_unique<core::Host>(ho);
  impl_->subscriber = impl_->host->participant()->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (!impl_->subscriber) throw core::DdsError("recorder: cannot create a subscriber");
  // Volatile command topics: a sample written before this recorder's reader matched is gone,
  // and a reader made only after discovering the writer matches it later than the components'
  // readers do (a console sends its box as soon as roi and sampler match). Their readers are
  // made now; every other topic is found by discovery.
  for (const auto& t :
       {TopicInfo{"lamina/roi/box", "lamina::BoundingBox", true, false, false},
        TopicInfo{"lamina/operator/command", "lamina::OperatorCommand", true, false, false},
        TopicInfo{"lamina/robot/program", "lamina::MotionProgram", true, false, false}}) {
    if (impl_->wanted(t.name)) impl_->discovered.push_back(t);
  }
  impl_->worker = std::thread([this] { impl_->run(); });
}

DdsRecorder::~DdsRecorder() { stop(); }

void DdsRecorder::stop() {
  if (!impl_ || !impl_->worker.joinable()) return;
  impl_->stopping = true;
  impl_->wake.notify_all();
  impl_->worker.join();
  impl_->host->participant()->delete_contained_entities();
  impl_->host.reset();
}

RecorderStats DdsRecorder::stats() const {
  std::lock_guard<std::mutex> lock(impl_->stats_mutex);
  return impl_->stats;
}

}  // namespace lamina::recorder
