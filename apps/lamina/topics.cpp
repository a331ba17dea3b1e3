// `lamina topics`: the topics seen on the domain, with their types and endpoints, knowing only
// what discovery announces.
#include <algorithm>
#include <chrono>
#include <condition_variable>
#include <iostream>
#include <map>
#include <mutex>
#include <set>
#include <sstream>

#include <fastdds/dds/domain/DomainParticipant.hpp>
#include <fastdds/dds/domain/DomainParticipantListener.hpp>
#include <fastdds/dds/subscriber/DataReader.hpp>
#include <fastdds/dds/subscriber/SampleInfo.hpp>
#include <fastdds/dds/subscriber/Subscriber.hpp>
#include <fastdds/dds/subscriber/qos/DataReaderQos.hpp>
#include <fastdds/dds/topic/Topic.hpp>
#include <fastdds/dds/topic/TypeSupport.hpp>
#include <fastdds/rtps/builtin/data/ReaderProxyData.h>
#include <fastdds/rtps/builtin/data/WriterProxyData.h>

#include "commands.hpp"
#include "lamina/core/errors.hpp"
#include "lamina/core/host.hpp"
#include "lamina/types/type_table.hpp"

#include "discovery.hpp"

using eprosima::fastrtps::types::ReturnCode_t;

namespace lamina::app {

namespace {

struct TopicsOptions {
  int domain = -1;
  double wait_s = 2.0;
  bool json = false;
  std::string profile = "loopback";
};

int topics(const TopicsOptions& o) {
  DiscoveryListener listener;
  core::Host host(tool_options(o.domain, o.profile, &listener, "lamina:topics"));
  std::this_thread::sleep_for(
      std::chrono::duration<double>(o.wait_s));  // discovery time is the point
  const auto all = listener.snapshot();
  if (o.json) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& [name, t] : all) {
      out.push_back({{"topic", name},
                     {"type", t.type_name},
                     {"writers", t.writers.size()},
                     {"readers", t.readers.size()},
                     {"reliable", t.reliability == fdds::RELIABLE_RELIABILITY_QOS},
                     {"durability", durability_name(t.durability)}});
    }
    std::cout << out.dump(2) << "\n";
    return 0;
  }
  std::printf("%-40s %-28s %7s %7s\n", "TOPIC", "TYPE", "WRITERS", "READERS");
  for (const auto& [name, t] : all) {
    std::printf("%-40s %-28s %7zu %7zu\n", name.c_str(), t.type_name.c_str(), t.writers.size(),
                t.readers.size());
  }
  if (all.empty())
    std::cerr << "no topics seen on domain " << resolve_domain(o.domain) << " within " << o.wait_s
              << " s\n";
  return 0;
}

}  // namespace

void add_topics_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<TopicsOptions>();
  auto* cmd = app.add_subcommand(
      "topics", "List the topics seen on the domain (name, type, writers, readers)");
  cmd->add_option("--domain", o->domain, "DDS domain id (default $LAMINA_DOMAIN, else 0)")
      ->check(CLI::Range(0, 232));
  cmd->add_option("--wait", o->wait_s, "seconds to listen for discovery")
      ->check(CLI::Range(0.1, 600.0));
  cmd->add_flag("--json", o->json, "print JSON");
  cmd->add_option("--profile", o->profile, "participant profile");
  cmd->callback([&action, o] { action = [o] { return topics(*o); }; });
}

}  // namespace lamina::app
