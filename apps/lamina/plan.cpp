// `lamina plan VOLUME --box BOX.json [--registration REG.json] ... --out DIR`: the whole
// planning step from files. Composes the volume loader, roi (crop, fill, median), the sampler
// (light grid and rays) and the planner (layers, virtual force, velocity, verification, URScript),
// then writes plan.json, plan.csv, program.script and two pictures into DIR.
// Exit: 0 verified; 2 bad input; 3 planned but refused (files written, no program, the first
// violation on stderr).
#include <chrono>
#include <filesystem>
#include <iostream>

#include <nlohmann/json.hpp>

#include "commands.hpp"
#include "pipeline.hpp"
#include "lamina/core/clock.hpp"
#include "lamina/imaging/bounding_box.hpp"
#include "lamina/imaging_dds/box_transport.hpp"
#include "lamina/planner/picture.hpp"
#include "lamina/planner/plan.hpp"
#include "lamina/planner/plan_files.hpp"
#include "lamina/planner/plan_parameters.hpp"
#include "lamina/core/parameters.hpp"
#include "lamina/roi/roi.hpp"
#include "lamina/sampler/sampler.hpp"
#include "lamina/volume/volume_io.hpp"

namespace lamina::app {

namespace {

struct PlanCli {
  std::string volume, box, registration, calibration, out;
  std::uint32_t max_points = 48;
  // The planner's settings as the planner component reads them (planner::read_planner_settings):
  // from the flags below that were given, then from --set planner.NAME=VALUE.
  YAML::Node planner_params{YAML::NodeType::Map};
  std::vector<std::string> sets;
  std::uint32_t box_revision = 1;
  bool quiet = false;
};

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

int plan(const PlanCli& o) {
  auto progress = [&](const std::string& s) {
    if (!o.quiet) std::cerr << "plan: " << s << std::endl;
  };
  planner::PlanOptions po;
  try {
    YAML::Node node = YAML::Clone(o.planner_params);
    for (const auto& set : o.sets) {
      const auto eq = set.find('=');
      std::string name = eq == std::string::npos ? set : set.substr(0, eq);
      if (name.rfind("planner.", 0) == 0) name = name.substr(8);
      if (eq == std::string::npos || name.empty()) {
        std::cerr << "error: --set '" << set << "': expected planner.NAME=VALUE\n";
        return 2;
      }
      core::Parameters one;
      one.set_from_string(name, set.substr(eq + 1));
      node[name] = one.node()[name];
    }
    const core::Parameters params(node, "lamina plan");
    po = planner::read_planner_settings(params).plan;
    const auto unknown = params.unread();
    if (!unknown.empty()) {
      std::string known;
      for (const auto& n : planner::planner_setting_names())
        known += (known.empty() ? "" : ", ") + n;
      std::cerr << "error: lamina plan: unknown planner parameter '" << unknown.front()
                << "' (known: " << known << ")\n";
      return 2;
    }
    if (!o.calibration.empty()) po.tcp_offset_mm = planner::load_tcp_offset_json(o.calibration);
  } catch (const std::invalid_argument& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  std::optional<planner::RegistrationInput> registration;
  imaging::BoundingBox box;
  std::optional<imaging::Volume> volume;
  try {
    if (!o.registration.empty()) registration = planner::load_registration_json(o.registration);
    box = imaging::load_box_json(o.box);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  auto t = std::chrono::steady_clock::now();
  progress("loading " + o.volume);
  try {
    volume.emplace(volume::load_volume(o.volume));
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  const double load_ms = ms_since(t);

  SampledBox sampled;
  std::optional<planner::Plan> plan;
  try {
    progress("box '" + box.box_id + "': crop, fill and median (roi), light grid of at most " +
             std::to_string(o.max_points) + " points, rays to the upper and lower surfaces");
    // The same ids as the composed system gives (the roi names its filtered volume "<box>@<rev>"),
    // so that the same inputs give the same plan hash from files and over DDS.
    sampled = sample_box(*volume, box, o.max_points, o.box_revision);
    progress(std::to_string(sampled.samples.hits_upper()) + " upper and " +
             std::to_string(sampled.samples.hits_lower()) + " lower hits; planning");
    plan.emplace(planner::make_plan(sampled.grid, *volume, registration, po, core::realtime_ns()));
  } catch (const std::invalid_argument& e) {
    std::cerr << "error: " << o.box << ": " << e.what() << "\n";
    return 2;
  }
  try {
    progress("writing " + o.out);
    planner::write_plan_files(*plan, o.out);
    const std::filesystem::path dir(o.out);
    planner::save_profile_picture(*plan, (dir / "speed_force.png").string());
    planner::save_layers_picture(*volume, *plan, imaging::window_presets::kReconstruction,
                                 (dir / "layers.png").string());
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  const auto& tm = plan->timings;
  nlohmann::json summary = {
      {"verified", plan->verified()},
      {"plan_hash", plan->plan_hash},
      {"waypoints", plan->waypoints().size()},
      {"layers", plan->path.layer_count},
      {"grid", {sampled.samples.rows, sampled.samples.cols}},
      {"densify_factor", plan->densify_factor},
      {"scallop_mm", {{"light_grid", plan->grid_scallop_mm}, {"plan", plan->plan_scallop_mm}}},
      {"timings_ms",
       {{"load", load_ms},
        {"roi", sampled.roi_ms},
        {"sample", sampled.sample_ms},
        {"plan", tm.total_ms},
        {"virtual_force", tm.virtual_force_ms},
        {"verify", tm.verify_ms},
        {"script", tm.script_ms},
        {"packet", sampled.roi_ms + sampled.sample_ms + tm.total_ms}}},
      {"out", o.out}};
  if (!plan->verified()) {
    summary["first_violation"] = plan->violations.front().message;
    std::cout << summary.dump() << "\n";
    std::cerr << "plan refused: [" << plan->violations.front().check << "] "
              << plan->violations.front().message << " (" << plan->violations.size()
              << " violation(s); plan.json lists them; no program written)\n";
    return 3;
  }
  std::cout << summary.dump() << "\n";
  return 0;
}

}  // namespace

void add_plan_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<PlanCli>();
  auto* cmd = app.add_subcommand(
      "plan", "Plan, verify and write the layered grinding path and its URScript program");
  cmd->add_option("volume", o->volume, "volume file or DICOM folder")->required();
  cmd->add_option("--box", o->box, "bounding box (docs/BOX_FORMAT.md)")->required();
  cmd->add_option("--registration", o->registration,
                  "registration JSON with T_robot_image (without it the plan is refused)");
  cmd->add_option("--tool-calibration", o->calibration,
                  "tool calibration JSON with t_tool_tip_mm (lamina register pivot)");
  cmd->add_option("--out", o->out, "output folder")->required();
  // Each flag is one planner parameter, with the planner component's default and range.
  struct Flag {
    const char* flag;
    const char* parameter;
    const char* help;
    bool text;
  };
  static const Flag flags[] = {
      {"--cm", "c_m", "C_m of Eq. 20 (> 0; default 0.5)", false},
      {"--vmin", "v_min_mm_s", "v_min, mm/s (default 10)", false},
      {"--vmax", "v_max_mm_s", "v_max, mm/s (default 25)", false},
      {"--margin", "margin_mm", "margin M above the lower surface, mm (default 1)", false},
      {"--layer", "layer_mm", "maximum layer thickness d, mm (<= burr radius; default 0.5)", false},
      {"--burr-radius", "burr_radius_mm", "ball-end bit radius r_b, mm (default 1.5)", false},
      {"--velocity", "velocity", "image (Eq. 20) or constant (default image)", true},
      {"--constant-speed", "constant_speed_mm_s", "speed of the constant mode, mm/s (default 17.5)",
       false},
      {"--scallop", "scallop_mm",
       "largest ridge between passes, mm (0: plan on the light grid as sampled; default 0.1)",
       false},
      {"--force-radius", "force_radius_mm", "virtual force disc radius R, mm (default 2.5)", false},
      {"--force-threshold", "force_threshold", "virtual force threshold t in [0, 1] (default 0.5)",
       false},
      {"--force-profile", "force_profile", "weight profile: linear, uniform, gaussian", true},
      {"--max-registration-age", "max_registration_age_s",
       "oldest registration accepted, s (default 1800)", false},
  };
  for (const auto& f : flags) {
    const std::string parameter = f.parameter;
    if (f.text) {
      cmd->add_option_function<std::string>(
          f.flag, [o, parameter](const std::string& v) { o->planner_params[parameter] = v; },
          f.help);
    } else {
      cmd->add_option_function<double>(
          f.flag, [o, parameter](double v) { o->planner_params[parameter] = v; }, f.help);
    }
  }
  cmd->add_option("--set", o->sets,
                  "any planner parameter as the planner component takes it: planner.NAME=VALUE "
                  "(components/planner/README.md; e.g. planner.blend_max_mm=0.3)");
  cmd->add_option("--max-points", o->max_points, "the surgeon's maximum point count N (Eq. 2)");
  cmd->add_option("--box-revision", o->box_revision,
                  "the box edit this plan is for (as `lamina operator box --revision`)");
  cmd->add_flag("--quiet", o->quiet, "no progress lines on stderr");
  cmd->callback([&action, o] { action = [o] { return plan(*o); }; });
}

}  // namespace lamina::app
