#include "from_recording.hpp"

#include <cctype>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <optional>

#include <Eigen/Geometry>
#include <nlohmann/json.hpp>

#include "grinding_model.hpp"
#include "imagingPubSubTypes.h"
#include "lamina/imaging/bounding_box.hpp"
#include "lamina/imaging_dds/box_transport.hpp"
#include "lamina/imaging_dds/geometry.hpp"
#include "lamina/imaging_dds/volume_transport.hpp"
#include "lamina/recorder/cdr_codec.hpp"
#include "lamina/recorder/decode.hpp"
#include "lamina/recorder/recording.hpp"
#include "lamina/volume/volume_io.hpp"
#include "report.hpp"
#include "volumePubSubTypes.h"

namespace lamina::tools {

namespace {

using json = nlohmann::json;
using recorder::RecordedSample;

std::string enum_word(const json& v, const std::string& prefix) {
  std::string s = v.is_string() ? v.get<std::string>() : std::to_string(v.get<long>());
  if (s.rfind(prefix, 0) == 0) s = s.substr(prefix.size());
  for (auto& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

struct Extracted {
  std::optional<imaging::Volume> volume;
  std::string volume_error;
  std::optional<lamina::BoundingBox> box;
  std::optional<json> path, registration, status;
  std::int64_t box_ns = 0, mesh_ns = 0, pairs_ns = 0, path_ns = 0, volume_info_ns = 0,
               volume_done_ns = 0, registration_ns = 0;
  std::int64_t running_ns = 0, finished_ns = 0;
  std::vector<json> states, events;
};

Extracted extract(recorder::RecordingReader& r) {
  Extracted x;
  imaging::VolumeAssembler assembler;
  r.for_each({}, [&](const RecordedSample& s) {
    const auto t = s.reception_monotonic_ns;
    if (s.topic == "lamina/volume/info" && !x.volume) {
      if (auto info = recorder::decode_as<lamina::VolumeInfoPubSubType>(s.cdr)) {
        if (!assembler.on_info(*info)) x.volume_error = assembler.error();
        if (x.volume_info_ns == 0) x.volume_info_ns = t;
      }
    } else if (s.topic == "lamina/volume/chunks" && !x.volume) {
      if (auto chunk = recorder::decode_as<lamina::VolumeChunkPubSubType>(s.cdr)) {
        if (!assembler.on_chunk(*chunk)) x.volume_error = assembler.error();
      }
    } else if (s.topic == "lamina/roi/box") {
      if (!x.path) {  // the box the plan was made for: the last one before it
        x.box = recorder::decode_as<lamina::BoundingBoxPubSubType>(s.cdr);
        x.box_ns = t;
      }
    } else if (s.topic == "lamina/roi/mesh") {
      if (x.box_ns && !x.mesh_ns) x.mesh_ns = t;
    } else if (s.topic == "lamina/sampler/pairs") {
      if (x.box_ns && !x.pairs_ns) x.pairs_ns = t;
    } else if (s.topic == "lamina/planner/path") {
      auto j = recorder::sample_json(r.topic(s.topic)->type_name, s.cdr);
      if (j && j->value("verified", false)) {
        x.path = j;
        x.path_ns = t;
      }
    } else if (s.topic == "lamina/registration/result") {
      x.registration = recorder::sample_json("lamina::Registration", s.cdr);
      if (x.registration && x.registration->value("valid", false) && !x.registration_ns)
        x.registration_ns = t;
    } else if (s.topic == "lamina/robot/state") {
      if (auto j = recorder::sample_json("lamina::RobotState", s.cdr))
        x.states.push_back(std::move(*j));
    } else if (s.topic == "lamina/robot/motion_status") {
      if (auto j = recorder::sample_json("lamina::MotionStatus", s.cdr)) {
        const auto state = enum_word((*j)["state"], "MOTION_");
        if (state == "running" && !x.running_ns) x.running_ns = t;
        if (state == "completed" || state == "stopped" || state == "fault") x.finished_ns = t;
        (*j)["state"] = state;
        x.status = j;
      }
    } else if (s.topic == "lamina/safety/event") {
      if (auto j = recorder::sample_json("lamina::SafetyEvent", s.cdr)) {
        (*j)["received_monotonic_ns"] = t;
        x.events.push_back(std::move(*j));
      }
    }
    if (!x.volume && assembler.state() == imaging::VolumeAssembler::State::Complete) {
      x.volume = assembler.take_volume();
      x.volume_done_ns = t;
    }
    return true;
  });
  return x;
}

// The report's plan.json fields, from the GrindingPath.
json plan_json(const json& path) {
  json waypoints = json::array();
  for (const auto& w : path.at("waypoints")) {
    const auto& p = w.at("tip_image_mm");
    waypoints.push_back({{"kind", enum_word(w.at("kind"), "WAYPOINT_")},
                         {"layer", w.at("layer")},
                         {"tip_image_mm", {p.at("x"), p.at("y"), p.at("z")}},
                         {"speed_mm_s", w.at("speed_mm_s")}});
  }
  const double v_min = path.at("v_min_mm_s").get<double>(),
               v_max = path.at("v_max_mm_s").get<double>();
  return {{"plan_hash", path.at("plan_hash")},
          {"waypoint_count", path.at("waypoints").size()},
          {"layers", {{"count", path.at("layer_count")}}},
          {"options",
           {{"margin_mm", path.at("margin_mm")},
            {"layer_thickness_mm", path.at("layer_thickness_mm")},
            {"burr_radius_mm", path.at("burr_radius_mm")},
            {"velocity_mode", v_min == v_max ? "constant" : "image"},
            {"c_m", path.at("c_m")},
            {"v_min_mm_s", v_min},
            {"v_max_mm_s", v_max}}},
          {"waypoints", waypoints}};
}

Eigen::Matrix4d matrix_of(const json& transform) {
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  const auto& m = transform.at("m");
  for (int i = 0; i < 16; ++i) M(i / 4, i % 4) = m.at(static_cast<std::size_t>(i)).get<double>();
  return M;
}

// The bone left after the recorded motion: the grinding model's burr swept along the recorded
// TCP (ball centre r_b behind the tip along the tool's z), in the image via the registration.
imaging::Volume grind_along(const imaging::Volume& before, const std::vector<json>& states,
                            const Eigen::Matrix4d& T_robot_image, double burr_radius_mm) {
  auto volume = std::make_shared<imaging::Volume>(before);
  sim::ur5::GrindingParams gp;
  gp.burr_radius_mm = burr_radius_mm;
  sim::ur5::GrindingModel model(volume, T_robot_image, gp);
  std::optional<Eigen::Vector3d> prev;
  double prev_t = 0;
  for (const auto& s : states) {
    const auto& p = s.at("tcp_position_m");
    const auto& r = s.at("tcp_rotvec_rad");
    const Eigen::Vector3d rv(r[0].get<double>(), r[1].get<double>(), r[2].get<double>());
    const double angle = rv.norm();
    const Eigen::Matrix3d R = angle > 1e-12
                                  ? Eigen::AngleAxisd(angle, rv / angle).toRotationMatrix()
                                  : Eigen::Matrix3d::Identity();
    const Eigen::Vector3d centre =
        Eigen::Vector3d(p[0].get<double>(), p[1].get<double>(), p[2].get<double>()) -
        burr_radius_mm / 1000.0 * R.col(2);
    const double t = s.value("controller_time_s", 0.0);
    if (prev) model.step(*prev, centre, std::max(1e-4, t - prev_t));
    prev = centre;
    prev_t = t;
  }
  return model.volume();
}

}  // namespace

int write_report_from_recording(const RecordingReportOptions& o, std::ostream& out,
                                std::ostream& err) {
  // RecordingError (exit 2): not a recording.
  auto reader = std::make_unique<recorder::RecordingReader>(o.recording);
  err << "report: reading the recording " << o.recording << std::endl;
  Extracted x = extract(*reader);
  if (!reader->warning().empty()) err << "warning: " << reader->warning() << "\n";
  auto missing = [&](const std::string& what) {
    err << "error: " << o.recording << " has no " << what << ": a report needs it\n";
    return 1;
  };
  if (!x.volume)
    return missing("complete volume (lamina/volume/info + chunks)" +
                   (x.volume_error.empty() ? "" : ": " + x.volume_error));
  if (!x.box) return missing("bounding box (lamina/roi/box)");
  if (!x.path) return missing("verified plan (lamina/planner/path)");
  std::filesystem::create_directories(o.out);
  const std::filesystem::path out_dir(o.out);
  const std::filesystem::path inputs = out_dir / "from_recording";
  std::filesystem::create_directories(inputs);

  ReportInputs in;
  in.out = o.out;
  in.phantom_truth = o.phantom_truth;
  in.margin_step_mm = o.margin_step_mm;
  in.plan_pictures = false;
  in.original = (inputs / "original.nrrd").string();
  volume::save_volume(*x.volume, in.original);
  in.box = (inputs / "box.json").string();
  imaging::save_box_json(imaging::box_from_idl(*x.box), in.box);
  in.plan_json = (inputs / "plan.json").string();
  std::ofstream(in.plan_json) << plan_json(*x.path).dump(1);
  if (x.registration) {
    in.registration_json = (inputs / "registration.json").string();
    std::ofstream(in.registration_json) << x.registration->dump(1);
  }
  if (x.status) {
    in.status_json = (inputs / "motion_status.json").string();
    std::ofstream(in.status_json) << x.status->dump(1);
  }
  if (!x.states.empty()) {
    in.states_jsonl = (inputs / "robot_state.jsonl").string();
    std::ofstream f(in.states_jsonl);
    for (const auto& s : x.states) f << s.dump() << "\n";
  }
  in.safety_events = x.events;
  // Stage timings from arrival times at the recorder.
  nlohmann::ordered_json timings;
  auto ms = [](std::int64_t a, std::int64_t b) { return static_cast<double>(b - a) * 1e-6; };
  if (x.volume_info_ns && x.volume_done_ns)
    timings["volume on DDS: info -> last chunk"] = ms(x.volume_info_ns, x.volume_done_ns);
  if (x.volume_done_ns && x.registration_ns > x.volume_done_ns)
    timings["registration: volume complete -> Registration"] =
        ms(x.volume_done_ns, x.registration_ns);
  if (x.box_ns && x.mesh_ns) timings["roi: box -> surface mesh"] = ms(x.box_ns, x.mesh_ns);
  if (x.box_ns && x.pairs_ns) timings["sampler: box -> surface pairs"] = ms(x.box_ns, x.pairs_ns);
  if (x.box_ns && x.path_ns)
    timings["packet: box -> verified GrindingPath"] = ms(x.box_ns, x.path_ns);
  if (x.running_ns && x.finished_ns)
    timings["execution: running -> " + x.status->value("state", std::string("end"))] =
        ms(x.running_ns, x.finished_ns);
  in.timings_json = (inputs / "timings.json").string();
  std::ofstream(in.timings_json) << timings.dump(1);

  if (!o.ground.empty()) {
    in.ground = o.ground;
    in.note = "Rebuilt from the recording `" + o.recording + "`; the bone after grinding from `" +
              o.ground + "`.";
  } else {
    if (!x.registration || x.states.empty())
      return missing(
          "Registration and RobotState (needed to rebuild the ground bone without --ground)");
    err << "report: sweeping the burr along " << x.states.size() << " recorded TCP samples"
        << std::endl;
    const auto after =
        grind_along(*x.volume, x.states, matrix_of(x.registration->at("T_robot_image")),
                    x.path->at("burr_radius_mm").get<double>());
    in.ground = (inputs / "after_grinding.nrrd").string();
    volume::save_volume(after, in.ground);
    in.note = "Rebuilt from the recording `" + o.recording +
              "` alone. The bone after grinding is the simulator's grinding model swept along the "
              "recorded tool path, placed in the"
              " image with the recorded registration: the registration's own error is not in this "
              "margin (a scan after grinding, given"
              " as --ground, would have it).";
  }
  return write_report(in, out, err);
}

}  // namespace lamina::tools
