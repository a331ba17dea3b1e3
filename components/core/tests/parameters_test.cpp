#include "lamina/core/parameters.hpp"

#include <gtest/gtest.h>

using lamina::core::ParameterError;
using lamina::core::Parameters;

namespace {
Parameters make(const std::string& yaml) {
  return Parameters(YAML::Load(yaml), "component 'p' (probe)");
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ParameterError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Parameters, ReadsValuesAndDefaults) {
  auto p = make("{rate_hz: 125, name: arm, enabled: true}");
  EXPECT_EQ(p.get<int>("rate_hz", 1), 125);
  EXPECT_EQ(p.get<std::string>("name", ""), "arm");
  EXPECT_TRUE(p.get<bool>("enabled", false));
  EXPECT_DOUBLE_EQ(p.get<double>("missing", 2.5), 2.5);
}

TEST(Parameters, MissingRequiredNamesComponentAndParameter) {
  auto p = make("{}");
  const auto msg = error_of([&] { p.require<int>("count"); });
  EXPECT_NE(msg.find("component 'p' (probe)"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'count'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("missing"), std::string::npos) << msg;
}

TEST(Parameters, WrongTypeShowsTheValue) {
  auto p = make("{rate_hz: fast}");
  const auto msg = error_of([&] { p.get<double>("rate_hz", 1.0); });
  EXPECT_NE(msg.find("'rate_hz'"), std::string::npos) << msg;
  EXPECT_NE(msg.find("fast"), std::string::npos) << msg;
}

TEST(Parameters, RangeAndChoiceChecks) {
  auto p = make("{rate_hz: -3, mode: turbo, depth: 0}");
  const auto range = error_of([&] { p.get_double("rate_hz", 1, 0.1, 1000); });
  EXPECT_NE(range.find("[0.1, 1000]"), std::string::npos) << range;
  EXPECT_NE(range.find("-3"), std::string::npos) << range;
  const auto choice = error_of([&] { p.get_choice("mode", "text", {"text", "binary"}); });
  EXPECT_NE(choice.find("{text, binary}"), std::string::npos) << choice;
  EXPECT_NE(choice.find("turbo"), std::string::npos) << choice;
  EXPECT_EQ(error_of([&] { p.get_int("depth", 1, 1, 10); }).empty(), false);
  EXPECT_TRUE(error_of([&] { p.get_int("absent", 5, 1, 10); }).empty());
}

TEST(Parameters, NonFiniteIsRejected) {
  auto p = make("{x: .nan}");
  EXPECT_THROW(p.get_double("x", 0, -1e9, 1e9), ParameterError);
}

TEST(Parameters, UnreadParametersAreReported) {
  auto p = make("{rate_hz: 1, rate_hx: 2}");
  p.get<int>("rate_hz", 0);
  EXPECT_EQ(p.unread(), std::vector<std::string>{"rate_hx"});
}

TEST(Parameters, NonMappingParamsAreAnError) { EXPECT_THROW(make("[1, 2]"), ParameterError); }

TEST(Parameters, OverrideFromString) {
  auto p = make("{count: 1}");
  p.set_from_string("count", "42");
  EXPECT_EQ(p.get<int>("count", 0), 42);
}

TEST(Parameters, MakeParamsBuildsTypedValues) {
  const auto node =
      lamina::core::make_params({{"topic_prefix", "lamina/x"},
                                 {"rt_port", 30003},
                                 {"rate_hz", 62.5},
                                 {"exit_when_done", true},
                                 {"tracked_tools", std::vector<std::string>{"a", "b"}}});
  Parameters p(node, "component 'p' (probe)");
  EXPECT_EQ(p.get<std::string>("topic_prefix", ""), "lamina/x");
  EXPECT_EQ(p.get_int("rt_port", 0, 1, 65535), 30003);
  EXPECT_DOUBLE_EQ(p.get_double("rate_hz", 0, 0, 100), 62.5);
  EXPECT_TRUE(p.get<bool>("exit_when_done", false));
  EXPECT_EQ(p.get<std::vector<std::string>>("tracked_tools", {}),
            (std::vector<std::string>{"a", "b"}));
  // A value that YAML would read as another type stays what it was in code.
  const auto text = lamina::core::make_params({{"name", "1e3"}, {"flag", "true"}});
  EXPECT_EQ(text["name"].as<std::string>(), "1e3");
  EXPECT_EQ(text["flag"].as<std::string>(), "true");
}

TEST(Parameters, MakeParamsRefusesEmptyAndRepeatedNames) {
  EXPECT_THROW(lamina::core::make_params({{"", 1}}), ParameterError);
  EXPECT_THROW(lamina::core::make_params({{"a", 1}, {"a", 2}}), ParameterError);
}
