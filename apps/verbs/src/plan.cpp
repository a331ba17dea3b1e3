#include "lamina/core/bad_input.hpp"
#include "lamina/core/errors.hpp"
#include "lamina/verbs/plan.hpp"

#include <chrono>
#include <filesystem>
#include <optional>

#include <nlohmann/json.hpp>

#include "lamina/core/clock.hpp"
#include "lamina/core/parameters.hpp"
#include "lamina/imaging/bounding_box.hpp"
#include "lamina/planner/picture.hpp"
#include "lamina/planner/plan.hpp"
#include "lamina/planner/plan_files.hpp"
#include "lamina/planner/plan_parameters.hpp"
#include "lamina/verbs/sampled_box.hpp"
#include "lamina/volume/volume_io.hpp"

namespace lamina::verbs {

namespace {

// The planner's options from NAME=VALUE settings, read as the planner component reads its
// parameters (one set of names, defaults and ranges), and the tool calibration's offset.
planner::PlanOptions planner_options(const PlanOptions& o) {
  core::Parameters settings(YAML::Node(YAML::NodeType::Map), "lamina plan");
  for (const auto& setting : o.planner_settings) {
    const auto eq = setting.find('=');
    std::string name = eq == std::string::npos ? setting : setting.substr(0, eq);
    if (name.rfind("planner.", 0) == 0) name = name.substr(8);
    if (eq == std::string::npos || name.empty())
      throw core::Error("--set '" + setting + "': expected planner.NAME=VALUE");
    settings.set_from_string(name, setting.substr(eq + 1));
  }
  planner::PlanOptions po = planner::read_planner_settings(settings).plan;
  const auto unknown = settings.unread();
  if (!unknown.empty()) {
    std::string known;
    for (const auto& n : planner::planner_setting_names()) known += (known.empty() ? "" : ", ") + n;
    throw core::Error("lamina plan: unknown planner parameter '" + unknown.front() +
                      "' (known: " + known + ")");
  }
  if (!o.tool_calibration.empty()) {
    const auto calibrated = planner::load_tcp_offset_json(o.tool_calibration);
    po.tcp_offset_mm = planner::ball_centre_in_flange_mm(
        calibrated.point_flange_mm, calibrated.point, po.layers.burr_radius_mm);
  }
  return po;
}

double ms_since(std::chrono::steady_clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

int run_plan(const PlanOptions& o, std::ostream& out, std::ostream& err) {
  auto progress = [&](const std::string& line) {
    if (!o.quiet) err << "plan: " << line << std::endl;
  };
  planner::PlanOptions po = planner_options(o);
  std::optional<planner::RegistrationInput> registration;
  if (!o.registration.empty()) {
    registration =
        core::as_bad_input("", [&] { return planner::load_registration_json(o.registration); });
  }
  const imaging::BoundingBox box =
      core::as_bad_input("", [&] { return imaging::load_box_json(o.box); });
  auto t = std::chrono::steady_clock::now();
  progress("loading " + o.volume);
  const imaging::Volume volume =
      core::as_bad_input("", [&] { return volume::load_volume(o.volume); });
  const double load_ms = ms_since(t);

  SampledBox sampled;
  std::optional<planner::Plan> plan;
  try {
    progress("box '" + box.box_id + "': crop, fill and median (roi), light grid of at most " +
             std::to_string(o.max_points) + " points, rays to the upper and lower surfaces");
    // The same ids as the composed system gives (the roi names its filtered volume "<box>@<rev>"),
    // so that the same inputs give the same plan hash from files and over DDS.
    sampled = sample_box(volume, box, o.max_points, o.box_revision);
    progress(std::to_string(sampled.samples.hits_upper()) + " upper and " +
             std::to_string(sampled.samples.hits_lower()) + " lower hits; planning");
    plan.emplace(planner::make_plan(sampled.grid, volume, registration, po, core::realtime_ns()));
  } catch (const core::InvalidArgument& e) {
    throw core::Error(o.box + ": " + e.what());
  }
  core::as_bad_input("", [&] {
    progress("writing " + o.out);
    planner::write_plan_files(*plan, o.out);
    const std::filesystem::path dir(o.out);
    planner::save_profile_picture(*plan, (dir / "speed_force.png").string());
    planner::save_layers_picture(volume, *plan, imaging::window_presets::kReconstruction,
                                 (dir / "layers.png").string());
  });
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
    out << summary.dump() << "\n";
    err << "plan refused: [" << plan->violations.front().check << "] "
        << plan->violations.front().message << " (" << plan->violations.size()
        << " violation(s); plan.json lists them; no program written)\n";
    return kPlanRefused;
  }
  out << summary.dump() << "\n";
  return 0;
}

}  // namespace lamina::verbs
