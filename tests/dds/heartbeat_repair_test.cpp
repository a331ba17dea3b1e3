// A lost heartbeat sample costs the stream one period, not the writer's RTPS heartbeat period.
// Heartbeats are reliable: had a sample lost on the wire held back the later ones until the
// writer announced the gap (Fast DDS's default RTPS heartbeat period is 3 s, and the heartbeat
// profile sets none), one lost packet would silence a component for seconds and a monitor stop
// on R1_component_lost. Here one data message of a 5 Hz heartbeat stream is dropped on the wire
// (Fast DDS's test UDP transport, no shared memory, no intra-process delivery): the samples after
// it arrive on time (keep last 1 writer and reader), so the longest silence is two periods
// (400 ms) and must stay under three.
#include <gtest/gtest.h>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantFactory.hpp>
#include <fastdds/dds/publisher/DataWriter.hpp>
#include <fastdds/dds/publisher/Publisher.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/transport/test_UDPv4TransportDescriptor.h>
#include <fastrtps/xmlparser/XMLProfileManager.h>

#include <algorithm>
#include <chrono>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "commonPubSubTypes.h"
#include "lamina/core/clock.hpp"
#include "lamina/core/host.hpp"
#include "process.hpp"

namespace {

namespace fdds = eprosima::fastdds::dds;
using eprosima::fastrtps::types::ReturnCode_t;

// A participant of the loopback profile whose only transport is UDP on 127.0.0.1 through the
// test shim, which drops the data messages with the given RTPS sequence numbers.
fdds::DomainParticipant* participant(int domain, std::vector<std::int64_t> drop) {
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  fdds::DomainParticipantQos q;
  EXPECT_EQ(factory->get_participant_qos_from_profile("loopback", q), ReturnCode_t::RETCODE_OK);
  auto shim = std::make_shared<eprosima::fastdds::rtps::test_UDPv4TransportDescriptor>();
  shim->interfaceWhiteList = {"127.0.0.1"};
  for (auto s : drop) {
    shim->sequenceNumberDataMessagesToDrop.emplace_back(static_cast<std::int32_t>(s >> 32),
                                                        static_cast<std::uint32_t>(s));
  }
  q.transport().use_builtin_transports = false;
  q.transport().user_transports.clear();
  q.transport().user_transports.push_back(shim);
  return factory->create_participant(static_cast<fdds::DomainId_t>(domain), q);
}

TEST(HeartbeatProfile, ALostSampleCostsOnePeriodNotTheRtpsHeartbeatPeriod) {
  // Same-process endpoints would bypass the transport; this test needs the wire.
  eprosima::fastrtps::LibrarySettingsAttributes library;
  library.intraprocess_delivery = eprosima::fastrtps::INTRAPROCESS_OFF;
  eprosima::fastrtps::xmlparser::XMLProfileManager::library_settings(library);
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  ASSERT_EQ(factory->load_XML_profiles_file(lamina::core::default_qos_file()),
            ReturnCode_t::RETCODE_OK);
  const int domain = lamina::testing::test_domain("heartbeat-repair");
  // The 3rd data message on the wire is the writer's 3rd heartbeat sample.
  fdds::DomainParticipant* writer_side = participant(domain, {3});
  fdds::DomainParticipant* reader_side = participant(domain, {});
  ASSERT_NE(writer_side, nullptr);
  ASSERT_NE(reader_side, nullptr);
  fdds::TypeSupport wtype(new lamina::HeartbeatPubSubType());
  fdds::TypeSupport rtype(new lamina::HeartbeatPubSubType());
  wtype.register_type(writer_side);
  rtype.register_type(reader_side);
  const std::string topic = "lamina/test/heartbeat_repair_" + std::to_string(domain);
  auto* wt = writer_side->create_topic(topic, wtype.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  auto* rt = reader_side->create_topic(topic, rtype.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  auto* pub = writer_side->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  auto* sub = reader_side->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  fdds::DataWriterQos wq;
  fdds::DataReaderQos rq;
  ASSERT_EQ(pub->get_datawriter_qos_from_profile("heartbeat_writer", wq), ReturnCode_t::RETCODE_OK);
  ASSERT_EQ(sub->get_datareader_qos_from_profile("heartbeat_reader", rq), ReturnCode_t::RETCODE_OK);
  wq.data_sharing().off();
  rq.data_sharing().off();
  auto* writer = pub->create_datawriter(wt, wq);
  auto* reader = sub->create_datareader(rt, rq);
  ASSERT_NE(writer, nullptr);
  ASSERT_NE(reader, nullptr);
  for (int i = 0; i < 500; ++i) {
    fdds::PublicationMatchedStatus ws;
    fdds::SubscriptionMatchedStatus rs;
    writer->get_publication_matched_status(ws);
    reader->get_subscription_matched_status(rs);
    if (ws.current_count > 0 && rs.current_count > 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }

  // 5 Hz for 3 s, as a component's host writes it; the reader notes when each sample arrives.
  std::vector<std::int64_t> arrivals_ns;
  std::thread take([&] {
    lamina::Heartbeat h;
    fdds::SampleInfo info;
    const auto until = std::chrono::steady_clock::now() + std::chrono::milliseconds(3500);
    while (std::chrono::steady_clock::now() < until) {
      if (!reader->wait_for_unread_message(eprosima::fastrtps::Duration_t(0, 20000000))) continue;
      while (reader->take_next_sample(&h, &info) == ReturnCode_t::RETCODE_OK) {
        if (info.valid_data) arrivals_ns.push_back(lamina::core::monotonic_ns());
      }
    }
  });
  lamina::Heartbeat h;
  h.component_name("volume");
  for (int i = 0; i < 15; ++i) {
    h.count(static_cast<std::uint64_t>(i + 1));
    writer->write(&h);
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
  }
  take.join();

  // Keep last 1: the lost sample is not delivered late, the ones after it are (13 or 14).
  EXPECT_GE(arrivals_ns.size(), 13u);
  EXPECT_LT(arrivals_ns.size(), 15u) << "the test transport dropped nothing: nothing was tested";
  std::int64_t longest_ns = 0;
  for (std::size_t i = 1; i < arrivals_ns.size(); ++i) {
    longest_ns = std::max(longest_ns, arrivals_ns[i] - arrivals_ns[i - 1]);
  }
  std::cout << "heartbeat stream with one sample lost: " << arrivals_ns.size()
            << " of 15 arrived, longest silence " << static_cast<double>(longest_ns) * 1e-6
            << " ms\n";
  EXPECT_LT(longest_ns, 600'000'000) << "the samples after a lost one waited for the writer's "
                                        "RTPS heartbeat (heartbeat_writer's heartbeatPeriod)";
  writer_side->delete_contained_entities();
  reader_side->delete_contained_entities();
  factory->delete_participant(writer_side);
  factory->delete_participant(reader_side);
}

}  // namespace

namespace {
// The heartbeat reader of the profile, on one participant, and one writer on another, on a
// topic of the test's own; both matched.
struct HeartbeatPair {
  fdds::DomainParticipant* writer_side = nullptr;
  fdds::DomainParticipant* reader_side = nullptr;
  fdds::DataWriter* writer = nullptr;
  fdds::DataReader* reader = nullptr;
};
}  // namespace

// One reader hears every component's and every tool's heartbeat: a bench of ten components
// with a few `lamina` tools beside it is more than Fast DDS's default of 10 instances per
// reader, and a monitor whose reader had no slot left saw a component that came back after a
// lapse as silent for good (R1_component_lost, re-arm refused).
TEST(HeartbeatProfile, OneReaderHearsFortyComponentsEachUnderItsOwnName) {
  auto* factory = fdds::DomainParticipantFactory::get_instance();
  ASSERT_EQ(factory->load_XML_profiles_file(lamina::core::default_qos_file()),
            ReturnCode_t::RETCODE_OK);
  const int domain = lamina::testing::test_domain("heartbeat-instances");
  HeartbeatPair p;
  p.writer_side = participant(domain, {});
  p.reader_side = participant(domain, {});
  ASSERT_NE(p.writer_side, nullptr);
  ASSERT_NE(p.reader_side, nullptr);
  fdds::TypeSupport wtype(new lamina::HeartbeatPubSubType());
  fdds::TypeSupport rtype(new lamina::HeartbeatPubSubType());
  wtype.register_type(p.writer_side);
  rtype.register_type(p.reader_side);
  const std::string topic = "lamina/test/heartbeat_instances_" + std::to_string(domain);
  auto* wt = p.writer_side->create_topic(topic, wtype.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  auto* rt = p.reader_side->create_topic(topic, rtype.get_type_name(), fdds::TOPIC_QOS_DEFAULT);
  fdds::DataWriterQos wq;
  fdds::DataReaderQos rq;
  auto* pub = p.writer_side->create_publisher(fdds::PUBLISHER_QOS_DEFAULT);
  auto* sub = p.reader_side->create_subscriber(fdds::SUBSCRIBER_QOS_DEFAULT);
  ASSERT_EQ(pub->get_datawriter_qos_from_profile("heartbeat_writer", wq), ReturnCode_t::RETCODE_OK);
  ASSERT_EQ(sub->get_datareader_qos_from_profile("heartbeat_reader", rq), ReturnCode_t::RETCODE_OK);
  // One writer stands for all the components here, so it must hold their instances too.
  wq.resource_limits().max_instances = 64;
  wq.resource_limits().max_samples = 64;
  wq.resource_limits().max_samples_per_instance = 1;
  p.writer = pub->create_datawriter(wt, wq);
  p.reader = sub->create_datareader(rt, rq);
  ASSERT_NE(p.writer, nullptr);
  ASSERT_NE(p.reader, nullptr);
  for (int i = 0; i < 500; ++i) {
    fdds::PublicationMatchedStatus ws;
    p.writer->get_publication_matched_status(ws);
    if (ws.current_count > 0) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::set<std::string> heard;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  lamina::Heartbeat h;
  fdds::SampleInfo info;
  for (int round = 0; heard.size() < 40 && std::chrono::steady_clock::now() < until; ++round) {
    for (int c = 0; c < 40; ++c) {
      h.component_name("component_" + std::to_string(c));
      h.count(static_cast<std::uint64_t>(round + 1));
      p.writer->write(&h);
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(200));
    while (p.reader->take_next_sample(&h, &info) == ReturnCode_t::RETCODE_OK)
      if (info.valid_data) heard.insert(h.component_name().to_string());
  }
  EXPECT_EQ(heard.size(), 40u) << "the reader kept " << heard.size() << " of 40 instances";
  p.writer_side->delete_contained_entities();
  p.reader_side->delete_contained_entities();
  factory->delete_participant(p.writer_side);
  factory->delete_participant(p.reader_side);
}
