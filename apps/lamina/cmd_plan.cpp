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
#include "lamina/roi/roi.hpp"
#include "lamina/sampler/sampler.hpp"
#include "lamina/volume/volume_io.hpp"

namespace lamina::app {

namespace {

struct PlanCli {
  std::string volume, box, registration, calibration, out;
  std::uint32_t max_points = 48;
  double c_m = 0.5, v_min = 10, v_max = 25, margin = 1, layer = 0.5, burr_radius = 1.5,
         scallop = 0.1;
  double force_radius = 2.5, force_threshold = 0.5, constant_speed = 17.5,
         max_registration_age_s = 1800;
  std::string velocity = "image", force_profile = "linear";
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
    po.layers.margin_mm = o.margin;
    po.layers.layer_thickness_mm = o.layer;
    po.layers.burr_radius_mm = o.burr_radius;
    po.velocity.c_m = o.c_m;
    po.velocity.v_min_mm_s = o.v_min;
    po.velocity.v_max_mm_s = o.v_max;
    po.velocity.constant_speed_mm_s = o.constant_speed;
    po.velocity.mode = o.velocity == "constant" ? planner::VelocityMode::Constant
                                                : planner::VelocityMode::ImageDriven;
    po.force.radius_mm = o.force_radius;
    po.force.threshold = o.force_threshold;
    po.force.profile = planner::parse_weight_profile(o.force_profile);
    po.scallop_tolerance_mm = o.scallop;
    po.max_registration_age_s = o.max_registration_age_s;
    if (!o.calibration.empty()) po.tcp_offset_mm = planner::load_tcp_offset_json(o.calibration);
    po.validate();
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
  cmd->add_option("--cm", o->c_m, "C_m of Eq. 20 (> 0)");
  cmd->add_option("--vmin", o->v_min, "v_min, mm/s");
  cmd->add_option("--vmax", o->v_max, "v_max, mm/s");
  cmd->add_option("--margin", o->margin, "margin M above the lower surface, mm");
  cmd->add_option("--layer", o->layer, "maximum layer thickness d, mm (<= burr radius)");
  cmd->add_option("--burr-radius", o->burr_radius, "ball-end bit radius r_b, mm");
  cmd->add_option("--velocity", o->velocity, "image (Eq. 20) or constant")
      ->check(CLI::IsMember({"image", "constant"}));
  cmd->add_option("--constant-speed", o->constant_speed, "speed of the constant mode, mm/s");
  cmd->add_option("--scallop", o->scallop,
                  "largest ridge between passes, mm (0: plan on the light grid as sampled)");
  cmd->add_option("--max-points", o->max_points, "the surgeon's maximum point count N (Eq. 2)");
  cmd->add_option("--force-radius", o->force_radius, "virtual force disc radius R, mm");
  cmd->add_option("--force-threshold", o->force_threshold, "virtual force threshold t in [0, 1]");
  cmd->add_option("--force-profile", o->force_profile, "weight profile: linear, uniform, gaussian");
  cmd->add_option("--max-registration-age", o->max_registration_age_s,
                  "oldest registration accepted, s");
  cmd->add_option("--box-revision", o->box_revision,
                  "the box edit this plan is for (as `lamina operator box --revision`)");
  cmd->add_flag("--quiet", o->quiet, "no progress lines on stderr");
  cmd->callback([&action, o] { action = [o] { return plan(*o); }; });
}

}  // namespace lamina::app
