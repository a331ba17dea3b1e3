#include "lamina/core/lifecycle.hpp"

#include <gtest/gtest.h>

#include "lamina/core/component.hpp"
#include "lamina/core/errors.hpp"

using lamina::core::Component;
using lamina::core::ComponentContext;
using lamina::core::Lifecycle;
using lamina::core::transition_allowed;

TEST(Lifecycle, TransitionTable) {
  EXPECT_TRUE(transition_allowed(Lifecycle::Constructed, Lifecycle::Configured));
  EXPECT_TRUE(transition_allowed(Lifecycle::Configured, Lifecycle::Running));
  EXPECT_TRUE(transition_allowed(Lifecycle::Running, Lifecycle::Stopped));
  EXPECT_TRUE(transition_allowed(Lifecycle::Stopped, Lifecycle::Stopped));
  EXPECT_TRUE(transition_allowed(Lifecycle::Running, Lifecycle::Fault));
  EXPECT_FALSE(transition_allowed(Lifecycle::Constructed, Lifecycle::Running));
  EXPECT_FALSE(transition_allowed(Lifecycle::Running, Lifecycle::Configured));
  EXPECT_FALSE(transition_allowed(Lifecycle::Stopped, Lifecycle::Running));
}

namespace {
// Records the hooks it sees, to check the order the base class drives them in.
class Recorder : public Component {
 public:
  explicit Recorder(ComponentContext ctx) : Component(std::move(ctx)) {}
  std::vector<std::string> calls;
  bool fail_configure = false;

 protected:
  void on_configure() override {
    calls.push_back("configure");
    if (fail_configure) throw lamina::core::ParameterError("bad");
  }
  void on_start() override { calls.push_back("start"); }
  void on_stop() noexcept override { calls.push_back("stop"); }
};

ComponentContext ctx(const std::string& name) {
  ComponentContext c;
  c.name = name;
  c.type = "recorder";
  return c;
}
}  // namespace

TEST(Lifecycle, ComponentHooksRunInOrderAndStopIsIdempotent) {
  Recorder r(ctx("r"));
  EXPECT_EQ(r.state(), Lifecycle::Constructed);
  r.configure();
  EXPECT_EQ(r.state(), Lifecycle::Configured);
  r.start();
  EXPECT_EQ(r.state(), Lifecycle::Running);
  r.stop();
  r.stop();
  EXPECT_EQ(r.state(), Lifecycle::Stopped);
  EXPECT_EQ(r.calls, (std::vector<std::string>{"configure", "start", "stop"}));
}

TEST(Lifecycle, StartBeforeConfigureIsAnError) {
  Recorder r(ctx("r"));
  EXPECT_THROW(r.start(), lamina::core::Error);
  EXPECT_EQ(r.state(), Lifecycle::Constructed);
}

TEST(Lifecycle, FailedConfigureLeavesFaultAndCannotStart) {
  Recorder r(ctx("r"));
  r.fail_configure = true;
  EXPECT_THROW(r.configure(), lamina::core::ParameterError);
  EXPECT_EQ(r.state(), Lifecycle::Fault);
  EXPECT_THROW(r.start(), lamina::core::Error);
  r.stop();  // still safe
  EXPECT_EQ(r.state(), Lifecycle::Stopped);
}

TEST(Lifecycle, ConfigureTwiceIsAnError) {
  Recorder r(ctx("r"));
  r.configure();
  EXPECT_THROW(r.configure(), lamina::core::Error);
}
