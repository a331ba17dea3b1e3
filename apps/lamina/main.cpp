// `lamina`: one executable for hosting components (`run`) and for the tools around them. Each
// verb is a function of apps/verbs (lamina::verbs::run_<verb>); this folder binds them to CLI11.
#include <stdlib.h>

#include <filesystem>
#include <iostream>

#include "commands.hpp"
#include "lamina/core/discovery_peers.hpp"
#include "lamina/core/errors.hpp"

int main(int argc, char** argv) {
  CLI::App app{"Lamina: robotics middleware for robot-assisted decompressive laminectomy"};
  app.require_subcommand(1);
  // DDS Security for every participant the command makes (docs: security/README.md). Set on
  // the top command and passed down as the environment, so the tools, the components and the
  // child processes a command starts all use it; options after the subcommand fall through here.
  std::string security_dir, security_role;
  app.add_option("--security", security_dir,
                 "DDS Security: the folder made by scripts/security (same as "
                 "$LAMINA_SECURITY_DIR); plain DDS without");
  app.add_option("--security-role", security_role,
                 "identity to use (default: the component's type for `run --only`, bench for a "
                 "composed run, console for the tools)");
  std::string peers;
  app.add_option("--peers", peers,
                 "unicast discovery to these hosts only, no multicast: IPv4 addresses, "
                 "comma-separated (same as $LAMINA_PEERS)");
  app.fallthrough();
  lamina::app::Action action;
  lamina::app::add_run_command(app, action);
  lamina::app::add_components_command(app, action);
  lamina::app::add_topics_command(app, action);
  lamina::app::add_echo_command(app, action);
  lamina::app::add_record_command(app, action);
  lamina::app::add_replay_command(app, action);
  lamina::app::add_info_command(app, action);
  lamina::app::add_phantom_command(app, action);
  lamina::app::add_sample_command(app, action);
  lamina::app::add_plan_command(app, action);
  lamina::app::add_operator_command(app, action);
  lamina::app::add_report_command(app, action);
  lamina::app::add_roi_command(app, action);
  lamina::app::add_bench_command(app, action);
  lamina::app::add_register_command(app, action);
  lamina::app::add_sim_command(app, action);

  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int rc = app.exit(e);
    return rc == 0 ? 0 : 2;
  }
  if (!security_dir.empty()) {
    ::setenv("LAMINA_SECURITY_DIR",
             std::filesystem::absolute(security_dir).lexically_normal().c_str(), 1);
  }
  if (!security_role.empty()) ::setenv("LAMINA_SECURITY_ROLE", security_role.c_str(), 1);
  if (!peers.empty()) {
    try {
      lamina::core::parse_discovery_peers(peers);
    } catch (const lamina::core::Error& e) {
      std::cerr << "error: --peers: " << e.what() << "\n";
      return 2;
    }
    ::setenv("LAMINA_PEERS", peers.c_str(), 1);
  }
  // The one place where errors become exit codes: every Lamina error says which it is (a
  // caller's mistake 2, a run-time failure 1); std::invalid_argument (from the standard
  // library's own parsers, std::stod and the like) is a caller's mistake too; anything else is
  // a failure.
  try {
    return action ? action() : 2;
  } catch (const lamina::core::Error& e) {
    std::cerr << "error: " << e.what() << "\n";
    return static_cast<int>(e.exit_code());
  } catch (const std::invalid_argument& e) {
    std::cerr << "error: " << e.what() << "\n";
    return static_cast<int>(lamina::core::ExitCode::kBadInput);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return static_cast<int>(lamina::core::ExitCode::kRuntimeFailure);
  }
}
