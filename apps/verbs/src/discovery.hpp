// What `lamina topics` and `lamina echo` share: a participant for looking at a running system
// from outside (the console's identity under DDS Security, no heartbeats), and a listener that
// collects every remote endpoint discovery announces.
#pragma once

#include <chrono>
#include <condition_variable>
#include <map>
#include <mutex>
#include <optional>
#include <set>
#include <string>

#include <fastdds/dds/domain/DomainParticipantListener.hpp>

#include "lamina/core/host.hpp"

namespace lamina::verbs {

namespace fdds = eprosima::fastdds::dds;
namespace rtps = eprosima::fastrtps::rtps;

std::string guid_string(const rtps::GUID_t& g);

// Collects every remote endpoint announced on the domain.
class DiscoveryListener : public fdds::DomainParticipantListener {
 public:
  struct TopicInfo {
    std::string type_name;
    std::set<std::string> writers;
    std::set<std::string> readers;
    fdds::ReliabilityQosPolicyKind reliability = fdds::BEST_EFFORT_RELIABILITY_QOS;
    fdds::DurabilityQosPolicyKind durability = fdds::VOLATILE_DURABILITY_QOS;
    fdds::OwnershipQosPolicyKind ownership = fdds::SHARED_OWNERSHIP_QOS;
  };

  void on_publisher_discovery(fdds::DomainParticipant*, rtps::WriterDiscoveryInfo&& info) override {
    std::lock_guard<std::mutex> lock(mutex_);
    auto& t = topics_[info.info.topicName().to_string()];
    t.type_name = info.info.typeName().to_string();
    const auto id = guid_string(info.info.guid());
    if (info.status == rtps::WriterDiscoveryInfo::REMOVED_WRITER) {
      t.writers.erase(id);
    } else {
      t.writers.insert(id);
      t.reliability = info.info.m_qos.m_reliability.kind;
      t.durability = info.info.m_qos.m_durability.kind;
      t.ownership = info.info.m_qos.m_ownership.kind;
    }
    changed_.notify_all();
  }

  void on_subscriber_discovery(fdds::DomainParticipant*,
                               rtps::ReaderDiscoveryInfo&& info) override {
    std::lock_guard<std::mutex> lock(mutex_);
    auto& t = topics_[info.info.topicName().to_string()];
    if (t.type_name.empty()) t.type_name = info.info.typeName().to_string();
    const auto id = guid_string(info.info.guid());
    if (info.status == rtps::ReaderDiscoveryInfo::REMOVED_READER) {
      t.readers.erase(id);
    } else {
      t.readers.insert(id);
    }
    changed_.notify_all();
  }

  std::map<std::string, TopicInfo> snapshot() {
    std::lock_guard<std::mutex> lock(mutex_);
    return topics_;
  }

  // Waits until a writer on `topic` is known; returns its info.
  std::optional<TopicInfo> wait_for_writer(const std::string& topic,
                                           std::chrono::nanoseconds timeout) {
    std::unique_lock<std::mutex> lock(mutex_);
    const bool found = changed_.wait_for(lock, timeout, [&] {
      auto it = topics_.find(topic);
      return it != topics_.end() && !it->second.writers.empty();
    });
    if (!found) return std::nullopt;
    return topics_.at(topic);
  }

 private:
  std::mutex mutex_;
  std::condition_variable changed_;
  std::map<std::string, TopicInfo> topics_;
};

core::HostOptions tool_options(int domain, const std::string& profile,
                               fdds::DomainParticipantListener* listener, const std::string& name);

const char* durability_name(fdds::DurabilityQosPolicyKind k);

}  // namespace lamina::verbs
