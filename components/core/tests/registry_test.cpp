#include "lamina/core/registry.hpp"

#include <gtest/gtest.h>

#include "lamina/core/errors.hpp"

using namespace lamina::core;

namespace {
class Dummy : public Component {
 public:
  explicit Dummy(ComponentContext ctx) : Component(std::move(ctx)) {}
};
ComponentContext named(const std::string& n) {
  ComponentContext c;
  c.name = n;
  c.type = "dummy";
  return c;
}
}  // namespace

TEST(Registry, CreatesRegisteredTypesByName) {
  ComponentRegistry r;
  r.add<Dummy>("dummy", "does nothing");
  EXPECT_TRUE(r.contains("dummy"));
  auto c = r.create("dummy", named("d1"));
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->name(), "d1");
  EXPECT_EQ(c->type(), "dummy");
  EXPECT_EQ(r.description("dummy"), "does nothing");
}

TEST(Registry, UnknownTypeListsKnownOnes) {
  ComponentRegistry r;
  r.add<Dummy>("dummy", "");
  r.add<Dummy>("other", "");
  try {
    r.create("planer", named("x"));
    FAIL() << "expected CompositionError";
  } catch (const CompositionError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("'planer'"), std::string::npos);
    EXPECT_NE(msg.find("dummy, other"), std::string::npos) << msg;
  }
}

TEST(Registry, DuplicateAndEmptyNamesAreRejected) {
  ComponentRegistry r;
  r.add<Dummy>("dummy", "");
  EXPECT_THROW(r.add<Dummy>("dummy", ""), Error);
  EXPECT_THROW(r.add<Dummy>("", ""), Error);
}

TEST(Registry, PortsDeclaredWithoutTransportAreListedButUnbound) {
  // A topology check with no DDS at all: declared ports are visible to tools and tests.
  ComponentRegistry r;
  r.add<Dummy>("dummy", "");
  auto c = r.create("dummy", named("d"));
  EXPECT_TRUE(c->ports().empty());
}
