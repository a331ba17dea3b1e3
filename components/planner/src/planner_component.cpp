// Glue: SurfacePairs + Registration + ToolCalibration + volume in, GrindingPath + MotionProgram
// out. The work is make_plan().
#include "lamina/planner/planner_component.hpp"

#include <chrono>
#include <cmath>
#include <optional>
#include <thread>
#include <sstream>

#include <spdlog/spdlog.h>

#include "imagingPubSubTypes.h"
#include "lamina/core/clock.hpp"
#include "lamina/imaging_dds/box_transport.hpp"
#include "lamina/imaging_dds/geometry.hpp"
#include "lamina/imaging_dds/volume_transport.hpp"
#include "lamina/planner/burr.hpp"
#include "lamina/planner/plan.hpp"
#include "lamina/planner/plan_parameters.hpp"
#include "lamina/planner/contact_approach.hpp"
#include "lamina/planner/robot_tour.hpp"
#include "planningPubSubTypes.h"
#include "registrationPubSubTypes.h"
#include "volumePubSubTypes.h"

namespace lamina::planner {

namespace {

SurfaceGrid grid_from_idl(const lamina::SurfacePairs& s) {
  SurfaceGrid g;
  g.volume_id = s.volume_id().to_string();
  g.box_id = s.box_id().to_string();
  g.box_revision = s.box_revision();
  g.rows = s.rows();
  g.cols = s.cols();
  g.up_image = imaging::vector_from_idl(s.up_direction());
  for (const auto& p : s.pairs()) {
    SurfaceCell c;
    c.row = p.row();
    c.col = p.col();
    c.upper_hit = p.upper_hit();
    c.lower_hit = p.lower_hit();
    c.upper_image_mm = imaging::vector_from_idl(p.upper_mm());
    c.lower_image_mm = imaging::vector_from_idl(p.lower_mm());
    g.cells.push_back(c);
  }
  return g;
}

class PlannerComponent : public core::Component {
 public:
  explicit PlannerComponent(core::ComponentContext ctx) : Component(std::move(ctx)) {
    const auto volume_prefix = params().get<std::string>("volume_prefix", "lamina/volume");
    path_out_ = &declare_output<lamina::GrindingPathPubSubType>(
        params().get<std::string>("path_topic", "lamina/planner/path"), "latched");
    // The command profile is volatile: an adapter that joins (or restarts) after the plan was
    // made would never get its program. A newly matched reader gets the current one again
    // (the adapter stores programs by plan hash and runs one only on an operator's EXECUTE).
    core::OutputEvents program_events;
    program_events.on_matched = [this](std::int32_t readers) {
      if (readers > program_readers_ && last_program_) {
        // Discovery is one-sided for a moment after the match; the reader may not know us yet.
        std::this_thread::sleep_for(std::chrono::milliseconds(100));
        program_out_->publish(*last_program_);
        log().info("program for plan {} sent again to a new reader",
                   last_program_->plan_hash().to_string());
      }
      program_readers_ = readers;
    };
    program_out_ = &declare_output<lamina::MotionProgramPubSubType>(
        params().get<std::string>("program_topic", "lamina/robot/program"), "command", {},
        program_events);
    declare_input<lamina::SurfacePairsPubSubType>(
        params().get<std::string>("pairs_topic", "lamina/sampler/pairs"), "latched",
        [this](const lamina::SurfacePairs& s, const core::SampleMeta&) {
          pairs_ = s;
          try_plan();
        });
    declare_input<lamina::RegistrationPubSubType>(
        params().get<std::string>("registration_topic", "lamina/registration/result"), "latched",
        [this](const lamina::Registration& r, const core::SampleMeta&) {
          registration_ = r;
          try_plan();
        });
    declare_input<lamina::ToolCalibrationPubSubType>(
        params().get<std::string>("calibration_topic", "lamina/registration/tool_calibration"),
        "latched", [this](const lamina::ToolCalibration& c, const core::SampleMeta&) {
          if (c.tool_id().to_string() != tool_id_) return;
          const Eigen::Vector3d t = imaging::vector_from_idl(c.t_tool_tip_mm());
          if (!c.accepted() || !t.allFinite() || !c.converged()) {
            log().error(
                "tool calibration of '{}' is not usable (accepted {}{}, converged {}, "
                "finite {})",
                tool_id_, c.accepted(), c.accepted() ? "" : ": " + c.refusal().to_string(),
                c.converged(), t.allFinite());
            return;
          }
          try {
            calibrated_point_ = parse_calibrated_point(c.point().to_string());
          } catch (const std::exception& e) {
            log().error("tool calibration of '{}': {}", tool_id_, e.what());
            return;
          }
          calibrated_tcp_mm_ = t;
          try_plan();
        });
    // OPERATOR_REGISTER_ROBOT: the robot registration's tour, a program like a plan.
    declare_input<lamina::OperatorCommandPubSubType>(
        params().get<std::string>("command_topic", "lamina/operator/command"), "command",
        [this](const lamina::OperatorCommand& c, const core::SampleMeta&) {
          if (c.action() == lamina::OPERATOR_REGISTER_ROBOT) plan_tour(c.command_id().to_string());
          if (c.action() == lamina::OPERATOR_CORRECT_OFFSET)
            plan_contact_approach(c.command_id().to_string());
        });
    declare_input<lamina::VolumeInfoPubSubType>(
        volume_prefix + "/info", "latched",
        [this](const lamina::VolumeInfo& info, const core::SampleMeta&) {
          if (!assembler_.on_info(info)) log().error("{}", assembler_.error());
          take_volume();
        });
    declare_input<lamina::VolumeChunkPubSubType>(
        volume_prefix + "/chunks", "bulk",
        [this](const lamina::VolumeChunk& c, const core::SampleMeta&) {
          if (!assembler_.on_chunk(c)) log().error("{}", assembler_.error());
          take_volume();
        });
  }

 protected:
  void on_configure() override {
    const auto settings = read_planner_settings(params());
    options_ = settings.plan;
    tool_id_ = settings.tool_id;
    // A fixed offset is already the ball's centre (read_planner_settings converted it).
    if (settings.tcp_offset_mm) calibrated_tcp_mm_ = settings.tcp_offset_mm;
    auto vec3 = [this](const char* name, const Eigen::Vector3d& fallback) -> Eigen::Vector3d {
      if (!params().has(name)) return fallback;
      const auto v = params().get<std::vector<double>>(name, {});
      if (v.size() != 3) params().fail(name, "must be three numbers [x, y, z] in mm (frame R)");
      return {v[0], v[1], v[2]};
    };
    tour_.centre_robot_mm = vec3("tour_centre_robot_mm", tour_.centre_robot_mm);
    tour_.half_extent_mm = vec3("tour_half_extent_mm", tour_.half_extent_mm);
    tour_.stations = static_cast<unsigned>(params().get_int("tour_stations", 8, 6, 12));
    tour_.speed_mm_s = params().get_double("tour_speed_mm_s", 50.0, 1.0, 100.0);
    tour_.dwell_s = params().get_double("tour_dwell_s", 2.5, 0.5, 60.0);
    tour_.tilt_deg = params().get_double("tour_tilt_deg", tour_.tilt_deg, 0.0, 30.0);
    contact_.clearance_mm =
        params().get_double("contact_clearance_mm", contact_.clearance_mm, 0.5, 20.0);
    contact_.depth_mm = params().get_double("contact_depth_mm", contact_.depth_mm, 0.1, 5.0);
    contact_.speed_mm_s = params().get_double("contact_speed_mm_s", contact_.speed_mm_s, 0.05, 5.0);
    contact_.contact_force_n =
        params().get_double("contact_force_n", contact_.contact_force_n, 0.1, 20.0);
    contact_.acceleration_m_s2 = options_.acceleration_m_s2;
    // The bit's drawing places the tour's stations before the bit is calibrated (the touches
    // calibrate it); no cut ever uses it.
    if (params().has("bit_drawing_ball_centre_mm"))
      bit_drawing_mm_ = vec3("bit_drawing_ball_centre_mm", Eigen::Vector3d::Zero());
    try {
      tour_.validate();
    } catch (const std::exception& e) {
      params().fail("tour_half_extent_mm", e.what());
    }
  }

 private:
  void take_volume() {
    if (assembler_.state() != imaging::VolumeAssembler::State::Complete) return;
    volume_id_ = assembler_.info()->volume_id().to_string();
    volume_ = assembler_.take_volume();
    try_plan();
  }

  // The tour in frame R alone: no registration, and the bit's calibration if there is one
  // (else its drawing: the touches on the tilted stations calibrate it).
  void plan_tour(const std::string& command_id) {
    if (command_id == last_tour_command_) return;  // the console re-sends until answered
    last_tour_command_ = command_id;
    if (!calibrated_tcp_mm_ && !bit_drawing_mm_) {
      log().error(
          "robot registration '{}': no tour: neither a calibration of '{}' nor the bit's drawing "
          "(bit_drawing_ball_centre_mm)",
          command_id, tool_id_);
      return;
    }
    RobotTour tour;
    const double r_b = options_.layers.burr_radius_mm;
    try {
      tour = make_robot_tour(
          tour_,
          calibrated_tcp_mm_ ? ball_centre_in_flange_mm(*calibrated_tcp_mm_, calibrated_point_, r_b)
                             : *bit_drawing_mm_,
          r_b);
    } catch (const std::exception& e) {
      log().error("robot registration '{}': no tour: {}", command_id, e.what());
      return;
    }
    const auto clearances = tour_floor_clearances_mm(tour, tour_);
    lamina::GrindingPath path;
    path.header().frame_id("R");
    path.header().stamp_ns(core::realtime_ns());
    path.plan_hash(tour.tour_hash);
    path.purpose(lamina::PATH_ROBOT_REGISTRATION);
    path.up_direction_robot(imaging::vector_to_idl(tour.up_robot));
    path.burr_radius_mm(r_b);
    path.v_min_mm_s(tour.speed_mm_s);
    path.v_max_mm_s(tour.speed_mm_s);
    path.dwell_s(tour.dwell_s);
    path.tcp_flange_mm(imaging::vector_to_idl(tour.tcp_offset_mm));
    path.max_tool_tilt_deg(tour.tilt_deg);
    path.verified(true);  // by construction: validate() bounds the region, speed and dwell
    for (std::size_t i = 0; i < tour.stations_robot_mm.size(); ++i) {
      lamina::Waypoint w;
      w.tip_robot_mm(imaging::vector_to_idl(tour.stations_robot_mm[i]));
      w.tip_image_mm(imaging::vector_to_idl(Eigen::Vector3d::Constant(std::nan(""))));
      w.speed_mm_s(tour.speed_mm_s);
      w.cell(static_cast<std::uint32_t>(i));
      w.floor_clearance_mm(clearances[i]);
      w.kind(lamina::WAYPOINT_RETRACT);
      path.waypoints().push_back(w);
    }
    path_out_->publish(path);
    publish_program("tour-", tour.tour_hash, tour.stations_robot_mm.size(), tour.urscript);
    log().info(
        "robot registration '{}': tour {} of {} stations around ({:.0f}, {:.0f}, {:.0f}) mm "
        "in R, {:.0f} mm/s, {:.1f} s at each, the bit tilted {:.0f} deg ({})",
        command_id, tour.tour_hash, tour.stations_robot_mm.size(), tour_.centre_robot_mm.x(),
        tour_.centre_robot_mm.y(), tour_.centre_robot_mm.z(), tour.speed_mm_s, tour.dwell_s,
        tour.tilt_deg, calibrated_tcp_mm_ ? "its calibration" : "its drawing, not calibrated yet");
  }

  // The offset correction's approach for the current plan (contact_approach.hpp).
  void plan_contact_approach(const std::string& command_id) {
    if (command_id == last_contact_command_) return;  // the console re-sends until answered
    if (!last_plan_ || !last_plan_->registration) {
      // Not answered: the same command, re-sent once the plan is there, is planned then.
      if (command_id != last_contact_waiting_)
        log().warn("offset correction '{}': no verified plan yet to approach the start of",
                   command_id);
      last_contact_waiting_ = command_id;
      return;
    }
    last_contact_command_ = command_id;
    ContactApproach a;
    try {
      a = make_contact_approach(*last_plan_, contact_);
    } catch (const std::exception& e) {
      log().error("offset correction '{}': no approach: {}", command_id, e.what());
      return;
    }
    const Eigen::Isometry3d T_image_robot(last_plan_->registration->T_robot_image.inverse());
    lamina::GrindingPath path;
    path.header().frame_id("R");
    path.header().stamp_ns(core::realtime_ns());
    path.plan_hash(a.approach_hash);
    path.registration_id(last_plan_->registration_id.substr(0, 64));
    path.box_id(last_plan_->box_id.substr(0, 64));
    path.purpose(lamina::PATH_CONTACT_APPROACH);
    path.up_direction_robot(imaging::vector_to_idl(a.up_robot));
    const auto& lo = last_plan_->options.layers;
    path.margin_mm(lo.margin_mm);
    path.layer_thickness_mm(lo.layer_thickness_mm);
    path.burr_radius_mm(lo.burr_radius_mm);
    path.v_min_mm_s(a.speed_mm_s);
    path.v_max_mm_s(a.travel_speed_mm_s);
    path.tcp_flange_mm(imaging::vector_to_idl(a.tcp_offset_mm));
    path.contact_expected_robot_mm(imaging::vector_to_idl(a.expected_contact_robot_mm));
    path.contact_force_n(a.contact_force_n);
    path.verified(true);  // by construction: above the floor, the plan's TCP and orientation
    const struct {
      Eigen::Vector3d tip;
      double speed, clearance;
      lamina::WaypointKind kind;
    } points[] = {{a.entry_robot_mm, a.travel_speed_mm_s, a.entry_floor_clearance_mm,
                   lamina::WAYPOINT_RETRACT},
                  {a.start_robot_mm, a.travel_speed_mm_s, a.start_floor_clearance_mm,
                   lamina::WAYPOINT_RETRACT},
                  {a.end_robot_mm, a.speed_mm_s, a.end_floor_clearance_mm, lamina::WAYPOINT_CUT}};
    for (const auto& p : points) {
      lamina::Waypoint w;
      w.tip_robot_mm(imaging::vector_to_idl(p.tip));
      w.tip_image_mm(imaging::vector_to_idl(T_image_robot * p.tip));
      w.speed_mm_s(p.speed);
      w.floor_clearance_mm(p.clearance);
      w.cell(kNoCell);
      w.kind(p.kind);
      path.waypoints().push_back(w);
    }
    path_out_->publish(path);
    publish_program("contact-", a.approach_hash, 3, a.urscript, a.contact_force_n);
    log().info(
        "offset correction '{}': approach {} down the start of plan {} (waypoint {}) from "
        "{:.1f} mm above the expected contact to {:.1f} mm below it at {:.1f} mm/s, stopping at "
        "{:.1f} N",
        command_id, a.approach_hash, a.plan_hash, a.start_waypoint, contact_.clearance_mm,
        contact_.depth_mm, a.speed_mm_s, a.contact_force_n);
  }

  void try_plan() {
    if (!pairs_ || !volume_ || !registration_ || !calibrated_tcp_mm_) return;
    // Pairs sampled on the filtered ROI name "<box>@<rev>"; any other id must be this volume's.
    const std::string pairs_volume = pairs_->volume_id().to_string();
    if (imaging::revision_of_derived_volume(pairs_volume) < 0 && pairs_volume != volume_id_) {
      log().warn("pairs of volume '{}' but the loaded volume is '{}': waiting", pairs_volume,
                 volume_id_);
      return;
    }
    RegistrationInput reg;
    reg.registration_id = registration_->registration_id().to_string();
    reg.T_robot_image = imaging::transform_from_idl(registration_->T_robot_image());
    reg.valid = registration_->valid();
    reg.stamp_ns = registration_->header().stamp_ns();
    reg.fre_image_tracker_mm = registration_->fre_image_tracker_mm();
    reg.fre_tracker_robot_mm = registration_->fre_tracker_robot_mm();
    reg.predicted_tre_mm = registration_->predicted_tre_mm();
    PlanOptions o = options_;
    Plan plan;
    try {
      // The planner's one quantity: the ball's centre in E, whatever point was calibrated.
      o.tcp_offset_mm =
          ball_centre_in_flange_mm(*calibrated_tcp_mm_, calibrated_point_, o.layers.burr_radius_mm);
      plan = make_plan(grid_from_idl(*pairs_), *volume_, reg, o, core::realtime_ns());
    } catch (const std::exception& e) {
      log().error("box '{}' r{}: no plan: {}", pairs_->box_id().to_string(), pairs_->box_revision(),
                  e.what());
      return;
    }
    publish(plan);
  }

  void publish(const Plan& plan) {
    lamina::GrindingPath path;
    path.header().frame_id("R");
    path.plan_hash(plan.plan_hash);
    path.registration_id(plan.registration_id.substr(0, 64));
    path.box_id(plan.box_id.substr(0, 64));
    path.up_direction_robot(imaging::vector_to_idl(plan.up_robot));
    const auto& o = plan.options;
    path.margin_mm(o.layers.margin_mm);
    path.layer_thickness_mm(o.layers.layer_thickness_mm);
    path.burr_radius_mm(o.layers.burr_radius_mm);
    path.v_min_mm_s(o.velocity.v_min_mm_s);
    path.v_max_mm_s(o.velocity.v_max_mm_s);
    path.c_m(o.velocity.c_m);
    path.layer_count(plan.path.layer_count);
    path.tcp_flange_mm(imaging::vector_to_idl(o.tcp_offset_mm +
                                              o.layers.burr_radius_mm * Eigen::Vector3d::UnitZ()));
    path.verified(plan.verified());
    path.waypoints().reserve(plan.waypoints().size());
    for (const auto& w : plan.waypoints()) {
      lamina::Waypoint out;
      out.tip_robot_mm(imaging::vector_to_idl(w.tip_robot_mm));
      out.tip_image_mm(imaging::vector_to_idl(w.tip_image_mm));
      out.speed_mm_s(w.speed_mm_s);
      out.blend_radius_mm(w.blend_radius_mm);
      out.layer(w.layer);
      out.cell(w.cell);
      out.virtual_force(w.virtual_force);
      out.floor_clearance_mm(w.floor_clearance_mm);
      switch (w.kind) {
        case WaypointKind::Cut:
          out.kind(lamina::WAYPOINT_CUT);
          break;
        case WaypointKind::Transit:
          out.kind(lamina::WAYPOINT_TRANSIT);
          break;
        case WaypointKind::Retract:
          out.kind(lamina::WAYPOINT_RETRACT);
          break;
      }
      path.waypoints().push_back(out);
    }
    path_out_->publish(path);
    if (!plan.verified()) {
      last_program_.reset();  // a refused plan replaces the last one: nothing may be re-sent
      last_plan_.reset();
      const auto& v = plan.violations.front();
      log().error("box '{}' r{}: plan refused ({} violations), first: [{}] {}", plan.box_id,
                  plan.box_revision, plan.violations.size(), v.check, v.message);
      return;
    }
    publish_program("plan-", plan.plan_hash, plan.waypoints().size(), plan.urscript);
    last_plan_ = plan;
    log().info(
        "plan {}: box '{}' r{}, {} waypoints in {} layers, {:.1f} ms (virtual force {:.1f} ms), "
        "registration '{}'",
        plan.plan_hash, plan.box_id, plan.box_revision, plan.waypoints().size(),
        plan.path.layer_count, plan.timings.total_ms, plan.timings.virtual_force_ms,
        plan.registration_id);
  }

  // The program of a verified plan or tour; the one sent again to a reader that matches late.
  void publish_program(const char* id_prefix, const std::string& hash, std::size_t moves,
                       const std::string& script, double stop_on_force_n = 0) {
    lamina::MotionProgram program;
    program.header().frame_id("R");
    program.program_id(id_prefix + std::to_string(++programs_));
    program.plan_hash(hash);
    program.waypoint_count(static_cast<std::uint32_t>(moves));
    program.script(script);
    program.stop_on_force_n(stop_on_force_n);
    program_out_->publish(program);
    last_program_ = program;
  }

  PlanOptions options_;
  RobotTourOptions tour_;
  ContactApproachOptions contact_;
  std::string last_contact_command_, last_contact_waiting_;
  std::optional<Plan>
      last_plan_;  // the latest verified plan: the one an offset correction approaches
  std::optional<Eigen::Vector3d>
      bit_drawing_mm_;  // ball centre in E, the tour's before a calibration
  std::string last_tour_command_;
  std::string tool_id_;
  // The calibrated point of the bit in the flange frame E and which point it is.
  std::optional<Eigen::Vector3d> calibrated_tcp_mm_;
  CalibratedPoint calibrated_point_ = CalibratedPoint::kBallCentre;
  core::Output<lamina::GrindingPath>* path_out_ = nullptr;
  core::Output<lamina::MotionProgram>* program_out_ = nullptr;
  imaging::VolumeAssembler assembler_;
  std::optional<imaging::Volume> volume_;
  std::string volume_id_;
  std::optional<lamina::SurfacePairs> pairs_;
  std::optional<lamina::Registration> registration_;
  std::uint64_t programs_ = 0;
  std::optional<lamina::MotionProgram> last_program_;
  std::int32_t program_readers_ = 0;
};

}  // namespace

void register_components(core::ComponentRegistry& registry) {
  std::vector<std::string> parameters = planner_setting_names();
  parameters.insert(
      parameters.end(),
      {"bit_drawing_ball_centre_mm", "calibration_topic", "command_topic", "contact_clearance_mm",
       "contact_depth_mm", "contact_force_n", "contact_speed_mm_s", "pairs_topic", "path_topic",
       "program_topic", "registration_topic", "tour_centre_robot_mm", "tour_dwell_s",
       "tour_half_extent_mm", "tour_speed_mm_s", "tour_stations", "tour_tilt_deg",
       "volume_prefix"});
  registry.add<PlannerComponent>(
      "planner", "layered grinding path, virtual force, image-driven speed, verified URScript",
      std::move(parameters));
}

}  // namespace lamina::planner
