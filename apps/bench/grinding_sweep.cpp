// `lamina bench grinding-sweep VOLUME --box BOX --registration REG --T-robot-image 16 numbers
//  --out sweep.json`: the paper's Tables 4 and 5 on the simulator: the same box planned with
// constant velocity and with the image-driven velocity at C_m 0.1 ... 0.9, each plan run on the
// UR5 simulator's motion and grinding model (offline, as fast as the CPU allows), then the force
// along the run and the bone left above the lower surface.
#include <chrono>
#include <fstream>
#include <iostream>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "bench.hpp"
#include "lamina/core/clock.hpp"
#include "lamina/planner/plan.hpp"
#include "lamina/planner/plan_files.hpp"
#include "lamina/volume/volume_io.hpp"
#include "margin.hpp"
#include "pipeline.hpp"
#include "ur5_simulator.hpp"

namespace lamina::app {

namespace {

struct SweepCli {
  std::string volume, box, registration, out;
  std::vector<double> T_robot_image;
  std::vector<double> c_m = {0.1, 0.3, 0.5, 0.7, 0.9};
  double margin = 1, layer = 0.5, burr_radius = 1.5, scallop = 0.1, constant_speed = 17.5;
  std::uint32_t max_points = 48;
};

int sweep(const SweepCli& o) {
  if (o.T_robot_image.size() != 16) {
    std::cerr << "error: --T-robot-image needs 16 numbers (row-major, mm), got "
              << o.T_robot_image.size() << "\n";
    return 2;
  }
  Eigen::Matrix4d T_RI;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) T_RI(r, c) = o.T_robot_image[static_cast<std::size_t>(r * 4 + c)];
  planner::RegistrationInput reg;
  imaging::BoundingBox box;
  std::optional<imaging::Volume> volume;
  SampledBox sampled;
  try {
    reg = planner::load_registration_json(o.registration);
    box = imaging::load_box_json(o.box);
    volume.emplace(volume::load_volume(o.volume));
    sampled = sample_box(*volume, box, o.max_points, 1);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  struct Mode {
    std::string name;
    double c_m;
  };
  std::vector<Mode> modes = {{"constant", 0.5}};
  for (double c : o.c_m) modes.push_back({"image", c});
  nlohmann::json runs = nlohmann::json::array();
  for (const auto& m : modes) {
    planner::PlanOptions po;
    po.layers.margin_mm = o.margin;
    po.layers.layer_thickness_mm = o.layer;
    po.layers.burr_radius_mm = o.burr_radius;
    po.scallop_tolerance_mm = o.scallop;
    po.velocity.mode =
        m.name == "constant" ? planner::VelocityMode::Constant : planner::VelocityMode::ImageDriven;
    po.velocity.c_m = m.c_m;
    po.velocity.constant_speed_mm_s = o.constant_speed;
    po.tcp_offset_mm = Eigen::Vector3d(0, 0, 180);
    planner::Plan plan;
    try {
      po.validate();
      plan = planner::make_plan(sampled.grid, *volume, reg, po, core::realtime_ns());
    } catch (const std::invalid_argument& e) {
      std::cerr << "error: " << e.what() << "\n";
      return 2;
    }
    if (!plan.verified()) {
      std::cerr << "error: the " << m.name
                << " plan was refused: " << plan.violations.front().message << "\n";
      return 1;
    }
    sim::ur5::SimOptions so;
    so.rt_port = so.secondary_port = so.dashboard_port = 0;
    so.start_running = true;
    so.volume = std::make_shared<imaging::Volume>(*volume);  // each run grinds its own copy
    so.T_robot_image_mm = T_RI;
    so.grinding.burr_radius_mm = o.burr_radius;
    so.protective_stop_force_n = 0;  // the sweep measures forces; nothing stops it
    const auto t0 = std::chrono::steady_clock::now();
    sim::ur5::Ur5Simulator simulator(so);
    const auto run = simulator.run_offline(plan.urscript, 900.0);
    const auto after = simulator.remaining_volume();
    double fsum = 0, fmax = 0;
    std::vector<double> f;
    for (const auto& s : run.samples) {
      if (!s.program_running) continue;
      f.push_back(s.force_n.norm());
    }
    for (double v : f) {
      fsum += v;
      fmax = std::max(fmax, v);
    }
    const double mean = f.empty() ? 0 : fsum / static_cast<double>(f.size());
    double sd = 0;
    for (double v : f) sd += (v - mean) * (v - mean);
    sd = f.size() > 1 ? std::sqrt(sd / static_cast<double>(f.size() - 1)) : 0;
    tools::MarginOptions mo;
    std::vector<Eigen::Vector3d> cut;
    for (const auto& w : plan.waypoints()) {
      if (w.kind == planner::WaypointKind::Cut) cut.push_back(w.tip_image_mm);
    }
    tools::limit_to_points(mo, box, cut);
    const auto margin = tools::measure_margin(*volume, *after, box, mo, nullptr);
    const double wall_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    std::cerr << "sweep: " << m.name
              << (m.name == "constant" ? "" : " C_m " + std::to_string(m.c_m).substr(0, 3)) << ": "
              << run.end << ", " << run.duration_s << " s of motion in " << wall_s
              << " s; force mean " << mean << " N, sd " << sd << " N; margin " << margin.mean
              << " +/- " << margin.stddev << " mm" << std::endl;
    runs.push_back({{"mode", m.name},
                    {"c_m", m.c_m},
                    {"plan_hash", plan.plan_hash},
                    {"completed", run.completed},
                    {"end", run.end},
                    {"duration_s", run.duration_s},
                    {"force_mean_n", mean},
                    {"force_max_n", fmax},
                    {"force_sd_n", sd},
                    {"margin_mean_mm", margin.mean},
                    {"margin_sd_mm", margin.stddev},
                    {"margin_positions", margin.measured},
                    {"removed_voxels", run.removed_voxels},
                    {"wall_s", wall_s}});
  }
  nlohmann::json out = {{"note",
                         "Each plan (the same box, registration and options; only the velocity law "
                         "differs) ran on the UR5 simulator's motion and "
                         "grinding model offline (no sockets, each 2 ms period ground before the "
                         "next, as fast as the CPU allows); the demo's main run "
                         "executes the C_m 0.5 plan over the real protocols in real time."},
                        {"runs", runs}};
  std::ofstream(o.out) << out.dump(1) << "\n";
  if (!std::ofstream(o.out, std::ios::app)) {
    std::cerr << "error: cannot write '" << o.out << "'\n";
    return 2;
  }
  std::cout << out.dump() << "\n";
  return 0;
}

}  // namespace

void add_grinding_sweep_bench(CLI::App& bench_command, Action& action) {
  auto o = std::make_shared<SweepCli>();
  CLI::App* bench = &bench_command;
  auto* cmd = bench->add_subcommand(
      "grinding-sweep",
      "Constant vs image-driven velocity at C_m 0.1..0.9 on the simulator (Tables 4, 5)");
  cmd->add_option("volume", o->volume, "volume file or DICOM folder")->required();
  cmd->add_option("--box", o->box, "bounding box")->required();
  cmd->add_option("--registration", o->registration,
                  "registration JSON (T_robot_image used by the plans)")
      ->required();
  cmd->add_option("--T-robot-image", o->T_robot_image,
                  "the true T_robot_image the simulator grinds with (16 numbers, row-major, mm)")
      ->required()
      ->expected(16);
  cmd->add_option("--cm", o->c_m, "C_m values")->delimiter(',');
  cmd->add_option("--margin", o->margin, "margin M, mm");
  cmd->add_option("--layer", o->layer, "layer thickness d, mm");
  cmd->add_option("--burr-radius", o->burr_radius, "burr radius r_b, mm");
  cmd->add_option("--scallop", o->scallop, "scallop tolerance, mm");
  cmd->add_option("--constant-speed", o->constant_speed, "speed of the constant baseline, mm/s");
  cmd->add_option("--out", o->out, "sweep.json to write")->required();
  cmd->callback([&action, o] { action = [o] { return sweep(*o); }; });
}

}  // namespace lamina::app
