#include "lamina/core/composition.hpp"

#include <gtest/gtest.h>

#include "lamina/core/errors.hpp"

using namespace lamina::core;

namespace {
std::string error_of(const std::string& yaml) {
  try {
    parse_composition(yaml, "bench.yaml");
  } catch (const CompositionError& e) {
    return e.what();
  }
  return "";
}
const char* kGood = R"(
domain: 7
participant_profile: loopback
components:
  - name: source
    type: probe_source
    params: {count: 10}
  - name: sink
    type: probe_sink
)";
}  // namespace

TEST(Composition, ParsesComponentsAndSettings) {
  auto spec = parse_composition(kGood, "bench.yaml");
  EXPECT_EQ(spec.domain_id, 7);
  ASSERT_EQ(spec.components.size(), 2u);
  EXPECT_EQ(spec.components[0].name, "source");
  EXPECT_EQ(spec.components[0].params["count"].as<int>(), 10);
  EXPECT_EQ(spec.components[1].type, "probe_sink");
}

TEST(Composition, OnlySelectsAndRejectsUnknownNames) {
  auto spec = parse_composition(kGood, "bench.yaml");
  select_components(spec, {"sink"});
  ASSERT_EQ(spec.components.size(), 1u);
  EXPECT_EQ(spec.components[0].name, "sink");
  auto again = parse_composition(kGood, "bench.yaml");
  EXPECT_THROW(select_components(again, {"planner"}), CompositionError);
}

TEST(Composition, OverridesSetParameters) {
  auto spec = parse_composition(kGood, "bench.yaml");
  apply_overrides(spec, {"source.count=99", "sink.summary=/tmp/x.json"});
  EXPECT_EQ(spec.components[0].params["count"].as<int>(), 99);
  EXPECT_EQ(spec.components[1].params["summary"].as<std::string>(), "/tmp/x.json");
  EXPECT_THROW(apply_overrides(spec, {"nobody.count=1"}), CompositionError);
  EXPECT_THROW(apply_overrides(spec, {"countonly"}), CompositionError);
}

TEST(Composition, ErrorsSayWhereAndWhat) {
  EXPECT_NE(error_of("components: [ {type: a}, {type: a} ]").find("duplicate component name 'a'"),
            std::string::npos);
  EXPECT_NE(error_of("components: []").find("non-empty list"), std::string::npos);
  EXPECT_NE(
      error_of("domian: 3\ncomponents: [{type: a}]").find("bench.yaml:1: unknown key 'domian'"),
      std::string::npos);
  EXPECT_NE(error_of("components:\n  - name: x\n").find("without 'type'"), std::string::npos);
  EXPECT_NE(error_of("domain: 400\ncomponents: [{type: a}]").find("[0, 232]"), std::string::npos);
  EXPECT_NE(error_of("components: [ {type: a").find("YAML syntax error"), std::string::npos);
}

// Found by fuzz_composition: a list where a name belongs made yaml-cpp's conversion error escape
// parse_composition (not a CompositionError, no line).
TEST(Composition, AValueOfTheWrongKindIsACompositionErrorWithItsLine) {
  for (const char* text :
       {"components:\n  - type: [a, b]\n", "components:\n  - {type: t, name: {x: 1}}\n",
        "? [a]\n: 1\ncomponents:\n  - type: t\n", "components:\n  - {[k]: 1, type: t}\n",
        "components:\n  - type: t\n    params: {? [a, b] : 1}\n"}) {
    try {
      lamina::core::parse_composition(text, "c.yaml");
      ADD_FAILURE() << "accepted: " << text;
    } catch (const lamina::core::CompositionError& e) {
      EXPECT_EQ(std::string(e.what()).rfind("c.yaml", 0), 0u) << e.what();
    }
  }
}
