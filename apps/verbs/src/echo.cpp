#include "lamina/verbs/echo.hpp"

#include <algorithm>
#include <chrono>
#include <sstream>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <nlohmann/json.hpp>

#include "discovery.hpp"
#include "lamina/core/errors.hpp"
#include "lamina/core/host.hpp"
#include "lamina/types/type_table.hpp"
#include "lamina/verbs/common.hpp"

using eprosima::fastrtps::types::ReturnCode_t;

namespace lamina::verbs {

namespace {

// Prints samples from `reader` as JSON lines until `count` or the deadline.
void print_samples(const EchoOptions& o, std::ostream& out, fdds::DataReader* reader,
                   const types::TypeEntry& entry, const std::string& type_name,
                   std::chrono::steady_clock::time_point deadline) {
  void* sample = entry.new_sample();
  long printed = 0;
  while ((o.count == 0 || printed < o.count) && std::chrono::steady_clock::now() < deadline) {
    if (!reader->wait_for_unread_message(eprosima::fastrtps::Duration_t(0, 100000000))) continue;
    fdds::SampleInfo si;
    while ((o.count == 0 || printed < o.count) &&
           reader->take_next_sample(sample, &si) == ReturnCode_t::RETCODE_OK) {
      if (!si.valid_data) continue;
      nlohmann::json data = entry.to_json(sample);
      if (o.meta) {
        const int64_t stamp = static_cast<int64_t>(si.source_timestamp.seconds()) * 1000000000 +
                              si.source_timestamp.nanosec();
        data = {{"topic", o.topic},
                {"type", type_name},
                {"source_timestamp_ns", stamp},
                {"data", data}};
      }
      out << data.dump() << "\n" << std::flush;
      ++printed;
    }
  }
  entry.delete_sample(sample);
  if (o.count > 0 && printed < o.count) {
    std::ostringstream why;
    why << printed << " of " << o.count << " samples within " << o.timeout_s << " s";
    throw core::RuntimeFailure(why.str());
  }
}

// Creates the topic and a subscriber for `type_name` on the host's participant.
std::pair<fdds::Topic*, fdds::Subscriber*> topic_and_subscriber(core::Host& host,
                                                                const std::string& topic_name,
                                                                const types::TypeEntry& entry,
                                                                const std::string& type_name) {
  fdds::DomainParticipant* participant = host.participant();
  fdds::TypeSupport type(entry.make_type_support());
  type.register_type(participant);
  fdds::Topic* topic = participant->create_topic(topic_name, type_name, fdds::TOPIC_QOS_DEFAULT);
  fdds::Subscriber* subscriber = participant->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  if (!topic || !subscriber)
    throw core::DdsError("cannot create topic/subscriber for '" + topic_name + "'");
  return {topic, subscriber};
}

// With the type given, the reader is made at once with the project's reader profile for the
// intent: a discovery-server client only hears of writers on topics it has endpoints on, so it
// cannot find the type from the writer first.
int echo_known_type(const EchoOptions& o, std::ostream& out, core::Host& host,
                    std::chrono::steady_clock::time_point deadline) {
  const auto* entry = types::find_type(o.type);
  if (!entry)
    throw core::Error("--type '" + o.type + "' is not a Lamina type (e.g. lamina::RobotState)");
  auto [topic, subscriber] = topic_and_subscriber(host, o.topic, *entry, o.type);
  fdds::DataReaderQos qos;
  if (subscriber->get_datareader_qos_from_profile(o.qos + "_reader", qos) !=
      ReturnCode_t::RETCODE_OK) {
    throw core::Error("--qos '" + o.qos +
                      "' is not a reader profile of the QoS file (telemetry, latched, command, "
                      "safety, bulk, heartbeat)");
  }
  // The profile's matching rules, but a deeper history: a printer must not drop a burst.
  if (qos.history().kind == fdds::KEEP_LAST_HISTORY_QOS)
    qos.history().depth = std::max(qos.history().depth, 1000);
  fdds::DataReader* reader = subscriber->create_datareader(topic, qos);
  if (!reader) throw core::DdsError("cannot create a reader on '" + o.topic + "'");
  print_samples(o, out, reader, *entry, o.type, deadline);
  host.participant()->delete_contained_entities();
  return 0;
}

}  // namespace

int run_echo(const EchoOptions& o, std::ostream& out, std::ostream& /*err*/) {
  DiscoveryListener listener;
  core::Host host(tool_options(o.domain, o.profile, &listener, "lamina:echo"));
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(o.timeout_s));
  if (!o.type.empty()) return echo_known_type(o, out, host, deadline);
  auto info =
      listener.wait_for_writer(o.topic, std::chrono::duration_cast<std::chrono::nanoseconds>(
                                            std::chrono::duration<double>(o.timeout_s)));
  if (!info) {
    std::ostringstream why;
    why << "no writer on topic '" << o.topic << "' seen on domain " << resolve_domain(o.domain)
        << " within " << o.timeout_s << " s (with a discovery server, give --type)";
    throw core::RuntimeFailure(why.str());
  }
  const auto* entry = types::find_type(info->type_name);
  if (!entry) {
    throw core::Error("topic '" + o.topic + "' has type '" + info->type_name +
                      "', which is not a Lamina type");
  }
  auto [topic, subscriber] = topic_and_subscriber(host, o.topic, *entry, info->type_name);
  // Match whatever the writer offers, so latched data arrives and exclusive owners are heard.
  fdds::DataReaderQos qos = fdds::DATAREADER_QOS_DEFAULT;
  qos.reliability().kind = info->reliability;
  qos.durability().kind = info->durability;
  qos.ownership().kind = info->ownership;
  qos.history().kind = fdds::KEEP_LAST_HISTORY_QOS;
  qos.history().depth = 100;
  fdds::DataReader* reader = subscriber->create_datareader(topic, qos);
  if (!reader) throw core::DdsError("cannot create a reader on '" + o.topic + "'");
  print_samples(o, out, reader, *entry, info->type_name, deadline);
  host.participant()->delete_contained_entities();
  return 0;
}

}  // namespace lamina::verbs
