// Glue: volume, tracker and robot samples in, FiducialSet, ToolCalibration and Registration out.
// The work is locate_block_fiducials(), register_paired_points(), LivePivot, TouchRegistration,
// predict_tre() and chain_robot_image().
#include "lamina/registration/registration_component.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>

#include <spdlog/spdlog.h>

#include "lamina/core/clock.hpp"
#include "lamina/imaging/phantom.hpp"
#include "lamina/imaging_dds/box_transport.hpp"
#include "lamina/imaging_dds/geometry.hpp"
#include "lamina/imaging_dds/volume_transport.hpp"
#include "lamina/registration/base_marker.hpp"
#include "lamina/registration/chain.hpp"
#include "lamina/registration/error_budget.hpp"
#include "lamina/registration/errors.hpp"
#include "lamina/registration/fiducials.hpp"
#include "lamina/registration/live_pivot.hpp"
#include "lamina/registration/quality.hpp"
#include "lamina/registration/rigid.hpp"
#include "lamina/registration/offset_correction.hpp"
#include "lamina/registration/touch_registration.hpp"
#include "imagingPubSubTypes.h"
#include "planningPubSubTypes.h"
#include "registrationPubSubTypes.h"
#include "robotPubSubTypes.h"
#include "trackerPubSubTypes.h"
#include "volumePubSubTypes.h"

namespace lamina::registration {

namespace {

Eigen::Isometry3d pose_of(const lamina::Pose& p) {
  const auto& q = p.orientation();
  return isometry_from_pose(
      Eigen::Vector3d(p.position_mm().x(), p.position_mm().y(), p.position_mm().z()),
      {q.w(), q.x(), q.y(), q.z()}, "pose");
}

// A tool's pose relative to the base marker M_B (frame N), from tracker frames in which both
// are valid (same frame number, marker RMS at most the limit), each frame once. A missing or
// unusable pose is dropped, never reused.
class RelativeToBase {
 public:
  explicit RelativeToBase(std::string base_tool = "M_B") : base_tool_(std::move(base_tool)) {}
  // T_N_tool when `p` (of the base or of the tool) completes a frame not returned before.
  std::optional<Eigen::Isometry3d> add(const lamina::ToolPose& p, double max_marker_rms_mm) {
    auto& slot = p.tool_id().to_string() == base_tool_ ? base_ : tool_;
    slot.reset();
    if (p.status() != lamina::TOOL_VALID || p.rms_error_mm() > max_marker_rms_mm)
      return std::nullopt;
    try {
      slot = std::make_pair(p.frame_number(), pose_of(p.pose_camera()));
    } catch (const std::exception&) {
      return std::nullopt;
    }
    if (!base_ || !tool_ || base_->first != tool_->first || base_->first == last_frame_)
      return std::nullopt;
    last_frame_ = base_->first;
    return pose_relative_to_base(base_->second, tool_->second);
  }

 private:
  std::string base_tool_;
  std::optional<std::pair<std::uint32_t, Eigen::Isometry3d>> base_, tool_;
  std::uint32_t last_frame_ = 0xffffffffu;
};

class RegistrationComponent : public core::Component {
  struct TrackerRobot;  // the tracker-to-robot stage, defined with the other state below
 public:
  explicit RegistrationComponent(core::ComponentContext ctx) : Component(std::move(ctx)) {
    const auto volume_prefix = params().get<std::string>("volume_prefix", "lamina/volume");
    fiducials_out_ = &declare_output<lamina::FiducialSetPubSubType>(
        params().get<std::string>("fiducials_topic", "lamina/registration/fiducials"), "latched");
    result_out_ = &declare_output<lamina::RegistrationPubSubType>(
        params().get<std::string>("result_topic", "lamina/registration/result"), "latched");
    calibration_out_ = &declare_output<lamina::ToolCalibrationPubSubType>(
        params().get<std::string>("calibration_topic", "lamina/registration/tool_calibration"),
        "latched");
    // The surgeon starts a tool's pivot calibration from the console or `lamina operator`.
    declare_input<lamina::OperatorCommandPubSubType>(
        params().get<std::string>("command_topic", "lamina/operator/command"), "command",
        [this](const lamina::OperatorCommand& c, const core::SampleMeta&) { on_command(c); });
    declare_input<lamina::VolumeInfoPubSubType>(
        volume_prefix + "/info", "latched",
        [this](const lamina::VolumeInfo& i, const core::SampleMeta&) {
          if (!assembler_.on_info(i)) log().error("{}", assembler_.error());
          take_volume();
        });
    declare_input<lamina::VolumeChunkPubSubType>(
        volume_prefix + "/chunks", "bulk",
        [this](const lamina::VolumeChunk& c, const core::SampleMeta&) {
          if (!assembler_.on_chunk(c)) log().error("{}", assembler_.error());
          take_volume();
        });
    core::QosOverrides tracker_rate;
    tracker_rate.deadline = std::chrono::milliseconds(150);  // 3 periods at 20 Hz (Vicra)
    declare_input<lamina::ToolPosePubSubType>(
        params().get<std::string>("tool_pose_topic", "lamina/tracker/tool_pose"), "telemetry",
        [this](const lamina::ToolPose& p, const core::SampleMeta&) { on_tool_pose(p); },
        tracker_rate);
    // The robot registration: the burr's position while the tour runs, and the tour itself
    // (the planner's PATH_ROBOT_REGISTRATION path: its burr radius and station count).
    core::QosOverrides robot_rate;
    robot_rate.deadline = std::chrono::milliseconds(100);  // >= the writer's 3 periods (24 ms CB3)
    declare_input<lamina::RobotStatePubSubType>(
        params().get<std::string>("robot_state_topic", "lamina/robot/state"), "telemetry",
        [this](const lamina::RobotState& r, const core::SampleMeta&) { on_robot_state(r); },
        robot_rate);
    declare_input<lamina::GrindingPathPubSubType>(
        params().get<std::string>("path_topic", "lamina/planner/path"), "latched",
        [this](const lamina::GrindingPath& g, const core::SampleMeta&) {
          if (g.purpose() == lamina::PATH_ROBOT_REGISTRATION) tour_ = g;
          if (g.purpose() == lamina::PATH_CONTACT_APPROACH) approach_ = g;
        });
    // Offset correction by contact: where the ur5_adapter's guarded move met the bone.
    declare_input<lamina::ContactMeasurementPubSubType>(
        params().get<std::string>("contact_topic", "lamina/robot/contact"), "latched",
        [this](const lamina::ContactMeasurement& m, const core::SampleMeta&) { on_contact(m); });
    // The surgeon's box is the planned target: the TRE is predicted at its centre.
    declare_input<lamina::BoundingBoxPubSubType>(
        params().get<std::string>("box_topic", "lamina/roi/box"), "command",
        [this](const lamina::BoundingBox& b, const core::SampleMeta&) { on_box(b); });
  }

 protected:
  void on_configure() override {
    base_tool_ = params().get<std::string>("base_tool", "M_B");
    block_tool_ = params().get<std::string>("block_tool", "M_R");
    average_frames_ = static_cast<std::size_t>(params().get_int("average_frames", 20, 1, 10000));
    tracker_noise_mm_ = params().get_double("tracker_noise_mm", 0.25, 0.0, 10.0);
    max_marker_rms_mm_ = params().get_double("max_marker_rms_mm", 0.5, 0.0, 100.0);
    if (params().has("target_image_mm")) {
      const auto t = params().get<std::vector<double>>("target_image_mm", {});
      if (t.size() != 3) params().fail("target_image_mm", "must be three numbers [x, y, z] in mm");
      target_image_mm_ = Eigen::Vector3d(t[0], t[1], t[2]);
    }
    if (params().has("T_robot_tracker")) {
      const auto rows = params().get<std::vector<std::vector<double>>>("T_robot_tracker", {});
      Eigen::Matrix4d M;
      if (rows.size() != 4) params().fail("T_robot_tracker", "must be 4 rows of 4 numbers");
      for (int r = 0; r < 4; ++r) {
        if (rows[static_cast<size_t>(r)].size() != 4)
          params().fail("T_robot_tracker", "must be 4 rows of 4 numbers");
        for (int c = 0; c < 4; ++c) M(r, c) = rows[static_cast<size_t>(r)][static_cast<size_t>(c)];
      }
      TrackerRobot given;
      try {
        given.T = checked_rigid(M, "T_robot_tracker");
      } catch (const std::exception& e) {
        params().fail("T_robot_tracker", e.what());
      }
      given.method = "parameter";
      given.fre_mm = params().get_double("fre_tracker_robot_mm", 0.0, 0.0, 100.0);
      robot_reg_ = given;
    } else if (params().has("fre_tracker_robot_mm")) {
      params().fail("fre_tracker_robot_mm",
                    "applies only to a T_robot_tracker given as a parameter");
    }
    touch_fle_mm_ = params().get_double("touch_fle_mm", 0.15, 0.0, 10.0);
    robot_repeatability_mm_ = params().get_double("robot_repeatability_mm", 0.03, 0.0, 10.0);
    robot_registration_duration_s_ =
        params().get_double("robot_registration_duration_s", 120.0, 5.0, 600.0);
    touch_options_.min_stations =
        static_cast<std::size_t>(params().get_int("robot_min_stations", 6, 3, 32));
    touch_options_.max_station_residual_mm =
        params().get_double("robot_max_station_residual_mm", 1.5, 0.1, 20.0);
    touch_options_.max_fre_mm = params().get_double("robot_max_fre_mm", 1.0, 0.05, 20.0);
    touch_options_.max_bit_sd_mm = params().get_double("bit_max_sd_mm", 0.3, 0.01, 5.0);
    touch_options_.max_bit_correction_mm =
        params().get_double("bit_max_correction_mm", 3.0, 0.1, 20.0);
    bit_tool_ = params().get<std::string>("bit_tool", "bit");
    offset_options_.max_correction_mm =
        params().get_double("max_offset_correction_mm", 1.0, 0.05, 5.0);
    offset_options_.detection_depth_mm =
        params().get_double("contact_detection_depth_mm", 0.0, 0.0, 1.0);
    robot_base_tool_ = params().get<std::string>("robot_base_tool", "");
    robot_base_in_N_ = RelativeToBase(base_tool_);
    robot_base_file_ = params().get<std::string>("robot_base_file", "");
    max_base_marker_shift_mm_ = params().get_double("max_base_marker_shift_mm", 1.0, 0.1, 20.0);
    if (!robot_base_file_.empty() && robot_base_tool_.empty())
      params().fail("robot_base_file", "needs robot_base_tool (the marker on the robot's base)");
    if (!robot_base_file_.empty() && std::filesystem::exists(robot_base_file_)) {
      try {
        base_record_ = load_base_marker(robot_base_file_);
      } catch (const std::exception& e) {
        params().fail("robot_base_file", e.what());
      }
      if (base_record_->tool_id != robot_base_tool_)
        params().fail("robot_base_file", "records the marker '" + base_record_->tool_id +
                                             "', robot_base_tool is '" + robot_base_tool_ + "'");
    }
    probe_tools_ = params().get<std::vector<std::string>>("probe_tools", {"M_P"});
    if (probe_tools_.empty())
      params().fail("probe_tools", "must name at least one probe (the first touches the burr)");
    pivot_duration_s_ = params().get_double("pivot_duration_s", 15.0, 1.0, 600.0);
    pivot_options_.min_poses =
        static_cast<std::size_t>(params().get_int("pivot_min_poses", 6, 4, 1000));
    pivot_options_.max_residual_rms_mm =
        params().get_double("pivot_max_residual_mm", 0.5, 0.01, 10.0);
    const auto balls = imaging::PhantomModel().ball_centres_marker_mm();
    block_model_mm_.assign(balls.begin(), balls.end());
  }

 private:
  void take_volume() {
    if (assembler_.state() != imaging::VolumeAssembler::State::Complete) return;
    volume_id_ = assembler_.info()->volume_id().to_string();
    const auto volume = assembler_.take_volume();
    image_fiducials_.clear();
    ball_sums_.assign(block_model_mm_.size(), Eigen::Vector3d::Zero());
    frames_used_ = 0;
    registered_ = false;
    if (!target_image_mm_) {
      const auto b = volume->physical_bounds();
      volume_centre_ = 0.5 * (b.min_mm + b.max_mm);
    }
    try {
      const auto located = locate_block_fiducials(*volume, block_model_mm_);
      image_fiducials_ = located.match.image_mm;
      lamina::FiducialSet set;
      set.header().frame_id("I");
      set.set_id(volume_id_ + "/block");
      for (std::size_t k = 0; k < image_fiducials_.size(); ++k) {
        lamina::Fiducial f;
        f.id(static_cast<std::uint32_t>(k));
        f.position_mm(imaging::vector_to_idl(image_fiducials_[k]));
        f.residual_mm(located.match.fit.residuals_mm[k]);
        set.fiducials().push_back(f);
      }
      fiducials_out_->publish(set);
      log().info("volume '{}': {} block fiducials found, model fit {:.3f} mm RMS", volume_id_,
                 image_fiducials_.size(), located.match.fit.fre_mm);
    } catch (const std::exception& e) {
      log().error("volume '{}': registration block not found: {}", volume_id_, e.what());
    }
  }

  void on_box(const lamina::BoundingBox& sample) {
    try {
      const imaging::BoundingBox box = imaging::box_from_idl(sample);
      const auto& b = box.bounds_mm;
      const Eigen::Vector4d centre_box(0.5 * (b[0] + b[1]), 0.5 * (b[2] + b[3]),
                                       0.5 * (b[4] + b[5]), 1.0);
      box_centre_image_mm_ = (box.T_image_box * centre_box).head<3>();
      box_name_ = box.box_id + "@" + std::to_string(sample.revision());
    } catch (const std::exception& e) {
      log().warn("box '{}' r{}: not a target for the TRE ({})", sample.box_id().to_string(),
                 sample.revision(), e.what());
      return;
    }
    // The transform is the same measurement: same id and stamp (its age), a new target.
    if (registered_ && !target_image_mm_) publish_registration();
  }

  // Where the TRE is predicted: the parameter, else the surgeon's box, else the volume's centre.
  std::pair<Eigen::Vector3d, std::string> target() const {
    if (target_image_mm_) return {*target_image_mm_, "parameter"};
    if (box_centre_image_mm_) return {*box_centre_image_mm_, "box:" + box_name_};
    return {volume_centre_, "volume_centre"};
  }

  // The whole chain at the current target (METHOD §4, Eq. 9): T_NI from the block, T_RN from
  // the touches (or the parameter), each stage's TRE there and the chain's. Same id and stamp
  // when only the target moved (publish_registration), a new one when a stage changed.
  void publish_registration() {
    const auto [where, what] = target();
    lamina::Registration out = last_;
    out.target_image_mm(imaging::vector_to_idl(where));
    const double tre_in = registered_
                              ? image_tracker_budget(image_fiducials_, where, image_fit_.fre_mm,
                                                     tracker_noise_mm_, frames_used_)
                                    .tre_mm
                              : -1.0;
    out.tre_image_tracker_mm(tre_in);
    double tre_nr = -1;
    if (registered_ && robot_reg_ && robot_reg_->stations_tracker_mm.size() >= 3) {
      try {
        tre_nr = touched_tre_mm(*robot_reg_, image_fit_.T_target_source * where);
      } catch (const std::exception& e) {
        log().warn("no TRE for the touched stations: {}", e.what());
      }
    }
    if (registered_ && robot_reg_ && robot_reg_->fixed_tre_mm > 0)
      tre_nr = robot_reg_->fixed_tre_mm;
    out.tre_tracker_robot_mm(tre_nr);
    // A stage given as a parameter states no error: it adds 0, and the inputs say so.
    out.predicted_tre_mm(registered_ ? chain_tre_mm(tre_in, tre_nr > 0 ? tre_nr : 0.0) : -1.0);
    out.inputs((inputs_ + ";target=" + what).substr(0, 255));
    result_out_->publish(out);
    log().info(
        "registration '{}': predicted TRE {:.3f} mm at the {} (image-tracker {:.3f} mm, "
        "tracker-robot {}){}",
        out.registration_id().to_string(), out.predicted_tre_mm(), what, tre_in,
        tre_nr > 0 ? fmt::format("{:.3f} mm", tre_nr)
                   : std::string(robot_reg_ ? "given, no error stated" : "none"),
        out.valid() ? "" : "; NOT valid for the robot: " + out.refusal().to_string());
  }

  // A stage changed: a new registration id, stamped now.
  void publish_new_registration() {
    lamina::Registration out;
    out.header().frame_id("R");
    out.header().stamp_ns(core::realtime_ns());
    out.registration_id(volume_id_ + "/r" + std::to_string(++count_));
    if (registered_) {
      imaging::transform_to_idl(image_fit_.T_target_source.matrix(), out.T_tracker_image());
      out.fre_image_tracker_mm(image_fit_.fre_mm);
    } else {
      out.fre_image_tracker_mm(-1);  // T_NI zero: the block not registered yet
    }
    out.fle_mm(tracker_noise_mm_);
    out.command_id(robot_command_id_.substr(0, 79));
    inputs_ = "volume=" + volume_id_ + ";tracker_frames=" + std::to_string(frames_used_);
    // Unknown transforms are zero matrices, never NaN (a monitor refuses non-finite input).
    if (robot_reg_) {
      imaging::transform_to_idl(robot_reg_->T.matrix(), out.T_robot_tracker());
      if (registered_)
        imaging::transform_to_idl((Eigen::Translation3d(offset_robot_mm_) *
                                   chain_robot_image(robot_reg_->T, image_fit_.T_target_source))
                                      .matrix(),
                                  out.T_robot_image());
      out.offset_correction_mm(offset_robot_mm_.dot(offset_up_robot_));
      out.offset_direction_robot(imaging::vector_to_idl(offset_up_robot_));
      if (offset_robot_mm_.norm() > 0)
        inputs_ += ";offset_correction=" + std::to_string(offset_robot_mm_.dot(offset_up_robot_));
      out.fre_tracker_robot_mm(robot_reg_->fre_mm);
      out.tracker_robot_method(robot_reg_->method);
      for (double r : robot_reg_->residuals_mm)
        if (out.tracker_robot_residuals_mm().size() < 32)
          out.tracker_robot_residuals_mm().push_back(r);
      out.tracker_robot_stamp_ns(static_cast<std::uint64_t>(robot_reg_->stamp_ns));
      out.probe_calibration_residual_mm(robot_reg_->probe_residual_mm);
      out.valid(registered_);
      if (!registered_)
        out.refusal(
            "no image-to-tracker registration yet (the block's balls in the volume, M_B "
            "and M_R in view)");
      inputs_ += ";" + (robot_reg_->method == "parameter" ? std::string("T_robot_tracker=parameter")
                                                          : robot_reg_->inputs);
    } else {
      out.valid(false);  // T_RN unknown: the chain to the robot is not closed
      out.tracker_robot_method("none");
      out.fre_tracker_robot_mm(-1);
      out.probe_calibration_residual_mm(-1);
      out.refusal(
          (robot_refusal_.empty()
               ? std::string("no tracker-to-robot registration yet (operator register-robot)")
               : "robot registration refused: " + robot_refusal_)
              .substr(0, 255));
    }
    last_ = out;
    publish_registration();
  }

  void on_start() override {
    add_timer(std::chrono::milliseconds(100), [this] {
      const auto now = core::monotonic_ns();
      if (pivot_ && now >= pivot_->deadline_ns) finish_pivot();
      // The tour ran and ended (its program stopped running a moment ago), or time is up.
      if (touch_ &&
          (now >= touch_->deadline_ns || (touch_->program_seen && touch_->program_ended_ns > 0 &&
                                          now - touch_->program_ended_ns > 500000000)))
        finish_touch();
    });
  }

  void on_command(const lamina::OperatorCommand& c) {
    if (c.action() != lamina::OPERATOR_CALIBRATE_TOOL &&
        c.action() != lamina::OPERATOR_REGISTER_ROBOT &&
        c.action() != lamina::OPERATOR_CORRECT_OFFSET)
      return;
    // The console re-sends a command until it sees the answer (a command sent while discovery
    // is one-sided is lost): a command id already started is not started again.
    const std::string command_id = c.command_id().to_string();
    if (std::find(started_commands_.begin(), started_commands_.end(), command_id) !=
        started_commands_.end())
      return;
    started_commands_.push_back(command_id);
    if (started_commands_.size() > 64) started_commands_.erase(started_commands_.begin());
    if (c.action() == lamina::OPERATOR_REGISTER_ROBOT) {
      start_touch(command_id, c.duration_s());
      return;
    }
    if (c.action() == lamina::OPERATOR_CORRECT_OFFSET) {
      offset_command_id_ = command_id;  // the planner plans the approach; on_contact answers
      return;
    }
    const std::string tool = c.tool_id().to_string();
    if (std::find(probe_tools_.begin(), probe_tools_.end(), tool) == probe_tools_.end()) {
      std::string known;
      for (const auto& t : probe_tools_) known += (known.empty() ? "" : ", ") + t;
      publish_refusal(
          tool, command_id,
          "not a tool this component calibrates from the tracker (probe_tools: " + known + ")");
      return;
    }
    if (pivot_) {
      publish_refusal(tool, command_id,
                      "the pivot calibration of '" + pivot_->tool +
                          "' is still collecting poses; start again when it has finished");
      return;
    }
    const double duration_s = c.duration_s() > 0 ? c.duration_s() : pivot_duration_s_;
    if (!(duration_s <= 600.0)) {
      publish_refusal(tool, command_id, "duration_s must be at most 600 s");
      return;
    }
    pivot_.emplace(tool, command_id, LivePivot(pivot_options_),
                   core::monotonic_ns() + static_cast<std::int64_t>(duration_s * 1e9), base_tool_);
    log().info("pivot calibration of '{}': collecting its poses relative to {} for {:.0f} s", tool,
               base_tool_, duration_s);
  }

  void finish_pivot() {
    const auto r = pivot_->live.finish();
    lamina::ToolCalibration out;
    out.header().stamp_ns(core::realtime_ns());
    out.tool_id(pivot_->tool);
    out.command_id(pivot_->command_id);
    out.reference_frame("N");
    // A probe pivoted in a divot keeps its tip fixed: the tip is what was calibrated.
    out.point("probe_tip");
    out.method(to_string(PivotMethod::kLeastSquares));
    out.poses_seen(static_cast<std::uint32_t>(r.poses_seen));
    out.accepted(r.accepted);
    const double nan = std::nan("");
    out.t_tool_tip_mm(imaging::vector_to_idl(Eigen::Vector3d::Constant(nan)));
    out.pivot_point_mm(imaging::vector_to_idl(Eigen::Vector3d::Constant(nan)));
    if (r.accepted) {
      const auto& c = r.calibration;
      out.t_tool_tip_mm(imaging::vector_to_idl(c.t_tool_tip_mm));
      out.pivot_point_mm(imaging::vector_to_idl(c.pivot_in_ref_mm));
      out.residual_rms_mm(c.residual_rms_mm);
      out.condition_number(c.diversity.condition_number);
      out.pose_count(static_cast<std::uint32_t>(r.poses_used));
      out.converged(c.converged);
      out.max_jaccard(c.diversity.max_jaccard);
      out.min_pair_angle_deg(c.diversity.min_pair_angle_deg);
      out.predicted_sd_mm(r.tip_sd_mm);
      log().info(
          "pivot calibration of '{}': tip ({:.2f}, {:.2f}, {:.2f}) mm, residual {:.3f} mm "
          "RMS, {} of {} poses",
          pivot_->tool, c.t_tool_tip_mm.x(), c.t_tool_tip_mm.y(), c.t_tool_tip_mm.z(),
          c.residual_rms_mm, r.poses_used, r.poses_seen);
    } else {
      out.refusal(r.refusal.substr(0, 255));
      out.pose_count(static_cast<std::uint32_t>(r.poses_used));
      log().warn("pivot calibration of '{}' refused: {}", pivot_->tool, r.refusal);
    }
    calibration_out_->publish(out);
    if (r.accepted)
      probe_tips_[pivot_->tool] = {r.calibration.t_tool_tip_mm, r.calibration.residual_rms_mm,
                                   r.tip_sd_mm};
    else
      probe_tips_.erase(pivot_->tool);  // a refused calibration withdraws the previous one
    pivot_.reset();
  }

  // --- Offset correction by contact (paper Sec. III.C, Fig. 8) -------------------------------
  // The guarded move of the planner's approach met the bone at the TCP; the plan expected the
  // tip there at contact_expected_robot_mm. The difference along N_d shifts T_robot_image (the
  // bone is that much higher or lower in R than the chain put it); more than the limit, or no
  // contact at all within the approach, and the registration is not trusted.
  void on_contact(const lamina::ContactMeasurement& m) {
    const std::string hash = m.plan_hash().to_string();
    if (!approach_ || approach_->plan_hash().to_string() != hash) return;  // not an approach
    if (hash == last_contact_hash_) return;  // the latched sample again
    last_contact_hash_ = hash;
    robot_command_id_ = offset_command_id_;
    if (!robot_reg_ || !registered_) {
      log().warn("offset correction for {}: no registration to correct", hash);
      return;
    }
    const Eigen::Vector3d up = imaging::vector_from_idl(approach_->up_direction_robot());
    const Eigen::Vector3d at(m.contact_tcp_robot_mm()[0], m.contact_tcp_robot_mm()[1],
                             m.contact_tcp_robot_mm()[2]);
    const auto c = correct_offset(imaging::vector_from_idl(approach_->contact_expected_robot_mm()),
                                  up, m.found(), at, offset_options_);
    if (!c.accepted) return distrust(c.refusal);
    offset_robot_mm_ += c.shift_robot_mm;
    offset_up_robot_ = up.normalized();
    log().info(
        "offset correction: contact {:.3f} mm {} the expected (force {:.2f} N): T_robot_image "
        "shifted {:.3f} mm along N_d in all",
        std::abs(c.delta_mm), c.delta_mm > 0 ? "above" : "below", m.force_n(),
        offset_robot_mm_.dot(offset_up_robot_));
    publish_new_registration();
  }

  void distrust(const std::string& why) {
    robot_reg_.reset();
    robot_refusal_ = why;
    offset_robot_mm_.setZero();
    log().error("{}", why);
    publish_new_registration();
  }

  // --- Tracker to robot by probe touches (touch_registration.hpp) ---------------------------
  void start_touch(const std::string& command_id, double duration_s) {
    auto refuse = [&](const std::string& why) {
      robot_reg_.reset();
      robot_refusal_ = why;
      robot_command_id_ = command_id;
      log().warn("robot registration '{}' refused: {}", command_id, why);
      publish_new_registration();
    };
    if (touch_) return refuse("a robot registration is still collecting; wait for its result");
    const auto tip = probe_tips_.find(probe_tools_.front());
    if (tip == probe_tips_.end())
      return refuse("the probe " + probe_tools_.front() +
                    " has no accepted calibration: calibrate it first (operator calibrate " +
                    probe_tools_.front() + ")");
    const double d = duration_s > 0 ? duration_s : robot_registration_duration_s_;
    if (!(d <= 600.0)) return refuse("duration_s must be at most 600 s");
    touch_.emplace(command_id, TouchRegistration(touch_options_),
                   core::monotonic_ns() + static_cast<std::int64_t>(d * 1e9), tip->second,
                   base_tool_);
    log().info(
        "robot registration '{}': touch the burr with {} at each station of the tour "
        "(collecting for up to {:.0f} s)",
        command_id, probe_tools_.front(), d);
  }

  void on_robot_state(const lamina::RobotState& r) {
    if (!touch_ || !tour_) return;
    const Eigen::Vector3d tcp_mm(r.tcp_position_m()[0] * 1e3, r.tcp_position_m()[1] * 1e3,
                                 r.tcp_position_m()[2] * 1e3);
    const Eigen::Vector3d rotvec(r.tcp_rotvec_rad()[0], r.tcp_rotvec_rad()[1],
                                 r.tcp_rotvec_rad()[2]);
    const Eigen::Vector3d v(r.tcp_speed_m_s()[0], r.tcp_speed_m_s()[1], r.tcp_speed_m_s()[2]);
    if (!tcp_mm.allFinite() || !rotvec.allFinite() || !v.allFinite() || !r.connected()) return;
    const bool running = r.program_running();
    if (running) {
      touch_->program_seen = true;
      touch_->program_ended_ns = 0;
    } else if (touch_->program_seen && touch_->program_ended_ns == 0) {
      touch_->program_ended_ns = core::monotonic_ns();
    }
    touch_->live.add_robot({static_cast<std::int64_t>(r.header().stamp_ns()),
                            ball_centre_from_tcp_mm(tcp_mm, rotvec, tour_->burr_radius_mm()),
                            rotation_from_rotvec(rotvec), v.norm() * 1e3, running});
  }

  void on_touch_pose(const lamina::ToolPose& p) {
    const auto T_N_P = touch_->probe_in_N.add(p, max_marker_rms_mm_);
    if (!T_N_P || !tour_) return;
    touch_->live.add_probe(
        {static_cast<std::int64_t>(p.header().stamp_ns()),
         ball_centre_from_probe_mm(*T_N_P, touch_->probe_tip.t_tip_mm, tour_->burr_radius_mm())});
  }

  // --- The marker on the robot's base (base_marker.hpp) -------------------------------------
  // Its pose relative to M_B, from frames where both are valid; the latest base_frames_ kept.
  void on_base_marker_pose(const lamina::ToolPose& p) {
    const auto T_N_marker = robot_base_in_N_.add(p, max_marker_rms_mm_);
    if (!T_N_marker) return;
    rb_recent_.push_back(*T_N_marker);
    if (rb_recent_.size() > kBaseFrames) rb_recent_.erase(rb_recent_.begin());
    if (rb_recent_.size() < kBaseFrames || !base_record_) return;
    if (++rb_frames_since_check_ < kBaseFrames) return;
    rb_frames_since_check_ = 0;
    const Eigen::Isometry3d T_RN_marker =
        tracker_robot_from_base_marker(*base_record_, mean_pose(rb_recent_));
    if (!robot_reg_ && robot_refusal_.empty()) {
      // A later day: T_RN from the marker alone, as old as the touch registration it came from.
      TrackerRobot m;
      m.T = T_RN_marker;
      m.method = "base_marker";
      m.fre_mm = -1;
      m.stamp_ns = base_record_->registered_unix_ns;
      m.fixed_tre_mm =
          std::hypot(base_record_->tre_tracker_robot_mm,
                     std::sqrt(2.0) * tracker_noise_mm_ / std::sqrt(double(kBaseFrames)));
      offset_robot_mm_.setZero();
      m.inputs = "T_robot_tracker=base_marker:" + base_record_->tool_id + " of " +
                 base_record_->source.substr(0, 60);
      robot_reg_ = m;
      // The bit as that day's touches calibrated it: the same bit, mounted the same way (a new
      // bit needs a new tour: OPERATOR_REGISTER_ROBOT).
      if (base_record_->bit_ball_centre_flange_mm) {
        publish_bit_calibration(*base_record_->bit_ball_centre_flange_mm, base_record_->bit_sd_mm,
                                0.0, 0, "", "base_marker_record");
        log().info("bit '{}' from the base marker record: ball centre ({:.3f}, {:.3f}, {:.3f}) mm",
                   bit_tool_, base_record_->bit_ball_centre_flange_mm->x(),
                   base_record_->bit_ball_centre_flange_mm->y(),
                   base_record_->bit_ball_centre_flange_mm->z());
      }
      log().info("tracker to robot from the base marker {} (registered {:.1f} h ago)",
                 base_record_->tool_id,
                 1e-9 *
                     static_cast<double>(core::realtime_ns() - base_record_->registered_unix_ns) /
                     3600.0);
      if (registered_) publish_new_registration();
      return;
    }
    if (!robot_reg_) return;
    // M_B against the robot: the registration's T_RN and the marker's must agree at the target.
    const Eigen::Vector3d target_N = image_fit_.T_target_source * target().first;
    const double moved = disagreement_at_mm(robot_reg_->T, T_RN_marker,
                                            registered_ ? target_N : Eigen::Vector3d::Zero());
    if (moved > max_base_marker_shift_mm_) {
      char why[200];
      std::snprintf(why, sizeof why,
                    "the base marker %s moved %.2f mm relative to the robot's base marker %s "
                    "since the registration (limit %.2f mm): register the robot again",
                    base_tool_.c_str(), moved, robot_base_tool_.c_str(), max_base_marker_shift_mm_);
      robot_reg_.reset();
      robot_refusal_ = why;
      log().error("{}", why);
      if (registered_) publish_new_registration();
    }
  }

  // The touches' predicted TRE at a target in N: with the bit calibrated by them, the joint
  // fit's, for a cut in the tour's mean orientation (error_budget.hpp).
  double touched_tre_mm(const TrackerRobot& m, const Eigen::Vector3d& target_N) const {
    if (m.tool_rotations.size() == m.stations_tracker_mm.size() && !m.tool_rotations.empty())
      return touch_budget_with_bit(m.stations_tracker_mm, m.tool_rotations, m.T,
                                   mean_rotation(m.tool_rotations), target_N, tracker_noise_mm_,
                                   m.mean_frames, touch_fle_mm_, robot_repeatability_mm_,
                                   m.probe_tip_sd_mm)
          .tre_mm;
    return touch_budget(m.stations_tracker_mm, target_N, tracker_noise_mm_, m.mean_frames,
                        touch_fle_mm_, robot_repeatability_mm_, m.probe_tip_sd_mm)
        .tre_mm;
  }

  // The bit's ball centre in E (from a tilted tour's touches, or a base marker record's copy).
  void publish_bit_calibration(const Eigen::Vector3d& centre, double sd_mm, double fre_mm,
                               std::size_t stations, const std::string& command_id,
                               const std::string& method) {
    lamina::ToolCalibration out;
    out.header().stamp_ns(core::realtime_ns());
    out.tool_id(bit_tool_.substr(0, 63));
    out.command_id(command_id.substr(0, 79));
    out.reference_frame("R");
    out.point("ball_centre");
    out.method(method.substr(0, 31));
    out.poses_seen(static_cast<std::uint32_t>(stations));
    out.pose_count(static_cast<std::uint32_t>(stations));
    const double nan = std::nan("");
    out.pivot_point_mm(imaging::vector_to_idl(Eigen::Vector3d::Constant(nan)));
    out.t_tool_tip_mm(imaging::vector_to_idl(centre));
    out.residual_rms_mm(fre_mm);
    out.predicted_sd_mm(sd_mm);
    out.converged(true);
    out.accepted(true);
    calibration_out_->publish(out);
  }

  // Right after a touch registration: the robot's base marker in R, stored with its date.
  void record_base_marker(const std::optional<Eigen::Vector3d>& bit_ball_centre_mm,
                          double bit_sd_mm) {
    if (robot_base_tool_.empty()) return;
    if (rb_recent_.size() < kBaseFrames) {
      log().warn("base marker {} not seen in the last {} frames: not recorded", robot_base_tool_,
                 kBaseFrames);
      return;
    }
    BaseMarkerRecord r;
    r.tool_id = robot_base_tool_;
    r.T_robot_marker = robot_reg_->T * mean_pose(rb_recent_);
    r.registered_unix_ns = robot_reg_->stamp_ns;
    const Eigen::Vector3d target_N = image_fit_.T_target_source * target().first;
    try {
      r.tre_tracker_robot_mm = touched_tre_mm(*robot_reg_, target_N);
    } catch (const std::exception&) {
      r.tre_tracker_robot_mm = 0;
    }
    r.source = robot_reg_->inputs;
    r.bit_ball_centre_flange_mm = bit_ball_centre_mm;
    r.bit_sd_mm = bit_sd_mm;
    base_record_ = r;
    rb_frames_since_check_ = 0;
    if (robot_base_file_.empty()) return;
    try {
      save_base_marker(robot_base_file_, r);
      log().info("base marker {} recorded in R ({})", robot_base_tool_, robot_base_file_);
    } catch (const std::exception& e) {
      log().error("base marker {}: {}", robot_base_tool_, e.what());
    }
  }

  void finish_touch() {
    const auto r = touch_->live.finish();
    offset_robot_mm_.setZero();  // a correction belongs to the registration it corrected
    robot_command_id_ = touch_->command_id;
    if (!tour_) {
      robot_reg_.reset();
      robot_refusal_ =
          "no robot registration tour was planned (the planner answers "
          "OPERATOR_REGISTER_ROBOT with one once the bit is calibrated)";
    } else if (!r.accepted) {
      robot_reg_.reset();
      robot_refusal_ = r.refusal;
    } else {
      TrackerRobot m;
      m.T = r.T_robot_tracker;
      m.method = "probe_touch";
      m.fre_mm = r.fre_mm;
      m.residuals_mm = r.residuals_mm;
      for (const auto& st : r.stations) {
        m.stations_tracker_mm.push_back(st.tracker_mm);
        if (r.bit_calibrated) m.tool_rotations.push_back(st.tool_rotation);
      }
      m.stamp_ns = core::realtime_ns();
      m.probe_residual_mm = touch_->probe_tip.residual_mm;
      m.probe_tip_sd_mm = touch_->probe_tip.tip_sd_mm;
      double frames = 0;
      for (const auto& st : r.stations) frames += static_cast<double>(st.probe_frames);
      m.mean_frames = frames / static_cast<double>(r.stations.size());
      m.inputs = "T_robot_tracker=probe_touch:" + std::to_string(r.stations.size()) +
                 " stations,tour=" + tour_->plan_hash().to_string().substr(0, 24);
      robot_reg_ = m;
      robot_refusal_.clear();
      std::optional<Eigen::Vector3d> bit;
      if (r.bit_calibrated)  // the tour's TCP less r_b, corrected by the fit
        bit = Eigen::Vector3d(tour_->tcp_flange_mm().x(), tour_->tcp_flange_mm().y(),
                              tour_->tcp_flange_mm().z()) -
              tour_->burr_radius_mm() * Eigen::Vector3d::UnitZ() + r.bit_correction_flange_mm;
      record_base_marker(bit, r.bit_sd_mm);
      if (bit) {
        publish_bit_calibration(*bit, r.bit_sd_mm, r.fre_mm, r.stations.size(), touch_->command_id,
                                "probe_touch_joint");
        log().info(
            "bit '{}' calibrated by the touches: ball centre ({:.3f}, {:.3f}, {:.3f}) mm in the "
            "flange frame, {:.3f} mm from the tour's, 1 sd {:.3f} mm (tilts spread {:.0f} deg)",
            bit_tool_, bit->x(), bit->y(), bit->z(), r.bit_correction_flange_mm.norm(), r.bit_sd_mm,
            r.tilt_spread_deg);
      } else
        log().warn("robot registration '{}': the bit is not calibrated: {}", touch_->command_id,
                   r.bit_refusal);
    }
    if (robot_reg_)
      log().info("robot registration '{}': {} stations, FRE {:.3f} mm ({} stops without a touch)",
                 robot_command_id_, r.stations.size(), r.fre_mm, r.stops_without_touch);
    else
      log().warn("robot registration '{}' refused: {}", robot_command_id_, robot_refusal_);
    touch_.reset();
    // Published either way: the console and `lamina operator register-robot` wait for the answer;
    // without the block's registration it is not valid yet, and register_now() closes the chain.
    publish_new_registration();
  }

  void publish_refusal(const std::string& tool, const std::string& command_id,
                       const std::string& why) {
    lamina::ToolCalibration out;
    out.header().stamp_ns(core::realtime_ns());
    out.tool_id(tool.substr(0, 63));
    out.command_id(command_id.substr(0, 79));
    out.accepted(false);
    out.refusal(why.substr(0, 255));
    const double nan = std::nan("");
    out.t_tool_tip_mm(imaging::vector_to_idl(Eigen::Vector3d::Constant(nan)));
    out.pivot_point_mm(imaging::vector_to_idl(Eigen::Vector3d::Constant(nan)));
    calibration_out_->publish(out);
    log().warn("pivot calibration of '{}' refused: {}", tool, why);
  }

  void on_tool_pose(const lamina::ToolPose& p) {
    const std::string id = p.tool_id().to_string();
    if (pivot_ && (id == pivot_->tool || id == base_tool_)) on_pivot_pose(p);
    if (touch_ && (id == probe_tools_.front() || id == base_tool_)) on_touch_pose(p);
    if (!robot_base_tool_.empty() && (id == robot_base_tool_ || id == base_tool_))
      on_base_marker_pose(p);
    if (id != base_tool_ && id != block_tool_) return;
    if (p.status() != lamina::TOOL_VALID || p.rms_error_mm() > max_marker_rms_mm_) {
      (id == base_tool_ ? base_ : block_).reset();  // a missing marker is missing, never stale
      return;
    }
    try {
      (id == base_tool_ ? base_ : block_) =
          std::make_pair(p.frame_number(), pose_of(p.pose_camera()));
    } catch (const std::exception& e) {
      log().warn("tool '{}' frame {}: unusable pose ({}), ignored", id, p.frame_number(), e.what());
      (id == base_tool_ ? base_ : block_).reset();
      return;
    }
    // Use a frame only when both markers come from the same tracker frame.
    if (!base_ || !block_ || base_->first != block_->first || base_->first == last_frame_) return;
    last_frame_ = base_->first;
    if (image_fiducials_.empty() || registered_) return;
    const Eigen::Isometry3d T_N_MR = pose_relative_to_base(base_->second, block_->second);
    for (std::size_t k = 0; k < block_model_mm_.size(); ++k)
      ball_sums_[k] += T_N_MR * block_model_mm_[k];
    if (++frames_used_ >= average_frames_) register_now();
  }

  // The pivoting tool relative to the base marker, from frames where both are valid.
  void on_pivot_pose(const lamina::ToolPose& p) {
    const auto T_N_tool = pivot_->tool_in_N.add(p, max_marker_rms_mm_);
    if (!T_N_tool) return;
    ToolPoseSample sample;
    sample.R_ref_tool = T_N_tool->linear();
    sample.p_tool_in_ref_mm = T_N_tool->translation();
    pivot_->live.add(sample);
  }

  void register_now() {
    offset_robot_mm_.setZero();  // a new image registration: its own correction, if any
    Points balls_N;
    for (const auto& b : ball_sums_) balls_N.push_back(b / static_cast<double>(frames_used_));
    try {
      image_fit_ = register_paired_points(image_fiducials_, balls_N, {}, "image fiducials",
                                          "tracker fiducials");
    } catch (const std::exception& e) {
      log().error("registration refused: {}", e.what());
      frames_used_ = 0;
      ball_sums_.assign(block_model_mm_.size(), Eigen::Vector3d::Zero());
      return;
    }
    // Each ball's residual after the image-to-tracker fit (its share of the FRE), in frame I.
    lamina::FiducialSet set;
    set.header().frame_id("I");
    set.set_id(volume_id_ + "/r" + std::to_string(count_ + 1) + "/fiducials");
    for (std::size_t k = 0; k < image_fiducials_.size(); ++k) {
      lamina::Fiducial f;
      f.id(static_cast<std::uint32_t>(k));
      f.position_mm(imaging::vector_to_idl(image_fiducials_[k]));
      f.residual_mm(image_fit_.residuals_mm[k]);
      set.fiducials().push_back(f);
    }
    fiducials_out_->publish(set);
    registered_ = true;
    log().info("image-to-tracker registration of '{}': FRE {:.3f} mm{}", volume_id_,
               image_fit_.fre_mm,
               robot_reg_ ? "" : "; no T_robot_tracker yet, not valid for the robot");
    publish_new_registration();
  }

  core::Output<lamina::FiducialSet>* fiducials_out_ = nullptr;
  core::Output<lamina::Registration>* result_out_ = nullptr;
  core::Output<lamina::ToolCalibration>* calibration_out_ = nullptr;
  std::string bit_tool_ = "bit";  // the robot's tool the touches calibrate
  // Offset correction by contact: the approach path, the command, the shift so far (R, mm).
  std::optional<lamina::GrindingPath> approach_;
  std::string offset_command_id_, last_contact_hash_;
  Eigen::Vector3d offset_robot_mm_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d offset_up_robot_ = Eigen::Vector3d::UnitZ();
  OffsetCorrectionOptions offset_options_;
  // A pivot calibration in progress: the tool, its poses so far, when to solve.
  struct Pivoting {
    Pivoting(std::string tool_id, std::string command, LivePivot pivot, std::int64_t deadline,
             const std::string& base_tool)
        : tool(std::move(tool_id)),
          command_id(std::move(command)),
          live(std::move(pivot)),
          deadline_ns(deadline),
          tool_in_N(base_tool) {}
    std::string tool;
    std::string command_id;
    LivePivot live;
    std::int64_t deadline_ns = 0;  // core::monotonic_ns()
    RelativeToBase tool_in_N;
  };
  std::optional<Pivoting> pivot_;
  std::vector<std::string> started_commands_;  // the latest 64 calibration command ids
  std::vector<std::string> probe_tools_;
  double pivot_duration_s_ = 15.0;
  LivePivotOptions pivot_options_;
  imaging::VolumeAssembler assembler_;
  std::string volume_id_;
  std::string base_tool_, block_tool_;
  std::size_t average_frames_ = 20;
  double tracker_noise_mm_ = 0.25, max_marker_rms_mm_ = 0.5;
  std::optional<Eigen::Vector3d> target_image_mm_;
  Eigen::Vector3d volume_centre_ = Eigen::Vector3d::Zero();
  std::optional<Eigen::Vector3d> box_centre_image_mm_;  // the surgeon's latest box, frame I
  std::string box_name_;                                // "<box id>@<revision>"
  lamina::Registration last_;  // the latest estimate, republished when the target moves
  std::string inputs_;
  PairedRegistration image_fit_;  // T_NI (T_target_source) from the block, valid once registered_
  // T_RN: given as a parameter, or measured by probe touches (then with its stations in N).
  struct TrackerRobot {
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    std::string method;  // "parameter" | "probe_touch"
    double fre_mm = 0;
    std::vector<double> residuals_mm;
    Points stations_tracker_mm;
    std::vector<Eigen::Matrix3d> tool_rotations;  // per station, when the touches fit the bit
    std::int64_t stamp_ns = 0;
    double probe_residual_mm = -1;
    double probe_tip_sd_mm = 0;
    double mean_frames = 1;
    double fixed_tre_mm = -1;  // base_marker: the stored registration's TRE and the marker's
    std::string inputs;
  };
  std::optional<TrackerRobot> robot_reg_;
  std::string robot_refusal_, robot_command_id_;
  struct ProbeTip {
    Eigen::Vector3d t_tip_mm = Eigen::Vector3d::Zero();
    double residual_mm = 0;
    double tip_sd_mm = 0;  // predicted 1 sd along the worst direction (live_pivot.hpp)
  };
  std::map<std::string, ProbeTip> probe_tips_;  // accepted live calibrations, by tool
  // A robot registration collecting: the touches so far, its probe's tip, when to solve.
  struct Touching {
    Touching(std::string command, TouchRegistration touch, std::int64_t deadline, ProbeTip tip,
             const std::string& base_tool)
        : command_id(std::move(command)),
          live(std::move(touch)),
          deadline_ns(deadline),
          probe_tip(tip),
          probe_in_N(base_tool) {}
    std::string command_id;
    TouchRegistration live;
    std::int64_t deadline_ns = 0;
    ProbeTip probe_tip;
    bool program_seen = false;          // the tour's program ran while collecting
    std::int64_t program_ended_ns = 0;  // ... and stopped running then (monotonic)
    RelativeToBase probe_in_N;
  };
  std::optional<Touching> touch_;
  static constexpr std::size_t kBaseFrames = 20;  // M_RB poses averaged (1 s at 20 Hz)
  std::string robot_base_tool_, robot_base_file_;
  double max_base_marker_shift_mm_ = 1.0;
  std::optional<BaseMarkerRecord> base_record_;
  RelativeToBase robot_base_in_N_;  // the robot's base marker relative to M_B
  std::vector<Eigen::Isometry3d> rb_recent_;
  std::size_t rb_frames_since_check_ = 0;
  std::optional<lamina::GrindingPath> tour_;
  TouchOptions touch_options_;
  double touch_fle_mm_ = 0.15, robot_repeatability_mm_ = 0.03;
  double robot_registration_duration_s_ = 120.0;
  Points block_model_mm_, image_fiducials_, ball_sums_;
  std::optional<std::pair<std::uint32_t, Eigen::Isometry3d>> base_, block_;
  std::uint32_t last_frame_ = 0xffffffffu;
  std::size_t frames_used_ = 0;
  std::size_t count_ = 0;
  bool registered_ = false;
};

}  // namespace

void register_components(core::ComponentRegistry& registry) {
  registry.add<RegistrationComponent>(
      "registration", "finds the block's balls and registers image, tracker and robot",
      {"T_robot_tracker",
       "average_frames",
       "base_tool",
       "bit_max_correction_mm",
       "bit_max_sd_mm",
       "bit_tool",
       "block_tool",
       "box_topic",
       "calibration_topic",
       "command_topic",
       "contact_detection_depth_mm",
       "contact_topic",
       "fiducials_topic",
       "fre_tracker_robot_mm",
       "max_base_marker_shift_mm",
       "max_marker_rms_mm",
       "max_offset_correction_mm",
       "path_topic",
       "pivot_duration_s",
       "pivot_max_residual_mm",
       "pivot_min_poses",
       "probe_tools",
       "result_topic",
       "robot_max_fre_mm",
       "robot_max_station_residual_mm",
       "robot_base_file",
       "robot_base_tool",
       "robot_min_stations",
       "robot_registration_duration_s",
       "robot_repeatability_mm",
       "robot_state_topic",
       "target_image_mm",
       "tool_pose_topic",
       "touch_fle_mm",
       "tracker_noise_mm",
       "volume_prefix"});
}

}  // namespace lamina::registration
