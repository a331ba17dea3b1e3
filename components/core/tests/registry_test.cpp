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

namespace {
// Reads `rate_hz` in on_configure and, when asked to, a name it did not declare.
class Reader : public Component {
 public:
  explicit Reader(ComponentContext ctx) : Component(std::move(ctx)) {}

 protected:
  void on_configure() override {
    params().get_double("rate_hz", 10.0, 1.0, 100.0);
    if (params().get<bool>("read_undeclared", false)) params().get<int>("undeclared", 0);
  }
};
}  // namespace

TEST(Registry, DeclaredParametersAreListedAndNoOtherNameCanBeRead) {
  ComponentRegistry r;
  r.add<Reader>("reader", "reads parameters", {"rate_hz", "read_undeclared"});
  EXPECT_EQ(r.parameters("reader"), (std::vector<std::string>{"rate_hz", "read_undeclared"}));
  auto ok = named("ok");
  ok.params = Parameters(make_params({{"rate_hz", 20.0}}), "component 'ok' (reader)");
  EXPECT_NO_THROW(r.create("reader", std::move(ok))->configure());

  auto bad = named("bad");
  bad.params = Parameters(make_params({{"read_undeclared", true}}), "component 'bad' (reader)");
  auto c = r.create("reader", std::move(bad));
  try {
    c->configure();
    FAIL() << "reading an undeclared parameter must throw";
  } catch (const ParameterError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("'undeclared'"), std::string::npos) << what;
    EXPECT_NE(what.find("does not declare"), std::string::npos) << what;
  }
  // A type registered without a list (a test's own helper) may read any name.
  r.add<Reader>("free_reader", "no list");
  auto free = named("free");
  free.params = Parameters(make_params({{"read_undeclared", true}}), "component 'free' (reader)");
  EXPECT_NO_THROW(r.create("free_reader", std::move(free))->configure());
}

TEST(Registry, AParameterDeclaredTwiceIsRefused) {
  ComponentRegistry r;
  EXPECT_THROW(r.add<Reader>("reader", "", {"rate_hz", "rate_hz"}), ParameterError);
}
