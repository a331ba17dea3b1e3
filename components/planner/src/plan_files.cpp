#include "lamina/planner/plan_files.hpp"

#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "lamina/core/errors.hpp"

namespace lamina::planner {

namespace {
using json = nlohmann::json;
json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

void write_file(const std::filesystem::path& p, const std::string& text) {
  std::ofstream f(p, std::ios::binary);
  f << text;
  f.close();
  if (!f) throw std::runtime_error("cannot write '" + p.string() + "'");
}

[[noreturn]] void bad(const std::string& path, const std::string& field, const std::string& why) {
  throw core::InvalidArgument(path + ": " + field + ": " + why);
}

json read_json(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw core::InvalidArgument(path + ": cannot open");
  try {
    return json::parse(f);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for a number beyond double
    throw core::InvalidArgument(path + ": not valid JSON: " + e.what());
  }
}

double number(const json& j, const std::string& path, const std::string& field) {
  if (!j.is_number()) bad(path, field, "must be a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) bad(path, field, "must be finite");
  return v;
}
}  // namespace

std::string plan_to_json(const Plan& plan) {
  const auto& o = plan.options;
  json j;
  j["plan_hash"] = plan.plan_hash;
  j["verified"] = plan.verified();
  json viol = json::array();
  for (const auto& v : plan.violations)
    viol.push_back({{"check", v.check}, {"waypoint", v.waypoint}, {"message", v.message}});
  j["violations"] = viol;
  j["volume_id"] = plan.volume_id;
  j["box_id"] = plan.box_id;
  j["box_revision"] = plan.box_revision;
  j["registration_id"] = plan.registration_id;
  if (plan.registration) {
    const auto& r = *plan.registration;
    json T = json::array();
    for (int i = 0; i < 4; ++i)
      T.push_back({r.T_robot_image(i, 0), r.T_robot_image(i, 1), r.T_robot_image(i, 2),
                   r.T_robot_image(i, 3)});
    j["registration"] = {{"T_robot_image", T},
                         {"valid", r.valid},
                         {"stamp_unix_s", static_cast<double>(r.stamp_ns) * 1e-9},
                         {"fre_image_tracker_mm", r.fre_image_tracker_mm},
                         {"fre_tracker_robot_mm", r.fre_tracker_robot_mm},
                         {"predicted_tre_mm", r.predicted_tre_mm}};
  }
  j["options"] = {
      {"margin_mm", o.layers.margin_mm},
      {"layer_thickness_mm", o.layers.layer_thickness_mm},
      {"burr_radius_mm", o.layers.burr_radius_mm},
      {"blend_max_mm", o.layers.blend_max_mm},
      {"retract_clearance_mm", o.layers.retract_clearance_mm},
      {"velocity_mode", o.velocity.mode == VelocityMode::Constant ? "constant" : "image"},
      {"v_min_mm_s", o.velocity.v_min_mm_s},
      {"v_max_mm_s", o.velocity.v_max_mm_s},
      {"c_m", o.velocity.c_m},
      {"constant_speed_mm_s", o.velocity.constant_speed_mm_s},
      {"force_radius_mm", o.force.radius_mm},
      {"force_threshold", o.force.threshold},
      {"force_profile", to_string(o.force.profile)},
      {"velocity_window", {o.force.window.level, o.force.window.width}},
      {"scallop_tolerance_mm", o.scallop_tolerance_mm},
      {"tcp_offset_mm", vec(o.tcp_offset_mm)}};
  j["grid"] = {{"rows", plan.grid_rows},
               {"cols", plan.grid_cols},
               {"plan_rows", plan.plan_rows},
               {"plan_cols", plan.plan_cols},
               {"passes_along_sampled_columns", plan.transposed},
               {"densify_factor", plan.densify_factor},
               {"stepover_mm", plan.grid_stepover_mm},
               {"scallop_mm", plan.grid_scallop_mm},
               {"plan_stepover_mm", plan.plan_stepover_mm},
               {"plan_scallop_mm", plan.plan_scallop_mm}};
  j["layers"] = {{"count", plan.path.layer_count},
                 {"max_pair_distance_mm", plan.path.max_pair_distance_mm},
                 {"cut_pairs", plan.path.cut_pairs},
                 {"thin_pairs", plan.path.thin_pairs},
                 {"missing_pairs", plan.path.missing_pairs}};
  j["up_image"] = vec(plan.up_image);
  j["up_robot"] = vec(plan.up_robot);
  const auto& t = plan.timings;
  j["timings_ms"] = {{"densify", t.densify_ms},
                     {"interpolation", t.interpolation_ms},
                     {"virtual_force", t.virtual_force_ms},
                     {"velocity", t.velocity_ms},
                     {"blends", t.blends_ms},
                     {"verify", t.verify_ms},
                     {"script", t.script_ms},
                     {"total", t.total_ms}};
  double length = 0, duration = 0;
  json wps = json::array();
  const auto& w = plan.waypoints();
  for (std::size_t i = 0; i < w.size(); ++i) {
    if (i > 0) {
      const double seg = (w[i].tip_image_mm - w[i - 1].tip_image_mm).norm();
      length += seg;
      duration += seg / w[i].speed_mm_s;
    }
    wps.push_back({{"kind", to_string(w[i].kind)},
                   {"layer", w[i].layer},
                   {"cell", w[i].cell == kNoCell ? json(nullptr) : json(w[i].cell)},
                   {"tip_image_mm", vec(w[i].tip_image_mm)},
                   {"tip_robot_mm", vec(w[i].tip_robot_mm)},
                   {"speed_mm_s", w[i].speed_mm_s},
                   {"blend_radius_mm", w[i].blend_radius_mm},
                   {"virtual_force", w[i].virtual_force},
                   {"cut_depth_mm", w[i].cut_depth_mm},
                   {"floor_clearance_mm", w[i].floor_clearance_mm}});
  }
  j["path_length_mm"] = length;
  j["nominal_duration_s"] = duration;
  j["waypoint_count"] = w.size();
  j["waypoints"] = wps;
  return j.dump(1) + "\n";
}

std::string plan_to_csv(const Plan& plan) {
  std::ostringstream os;
  os.precision(10);
  os << "index,kind,layer,cell,x_image_mm,y_image_mm,z_image_mm,x_robot_mm,y_robot_mm,z_robot_mm,"
        "speed_mm_s,blend_radius_mm,"
        "virtual_force,cut_depth_mm,floor_clearance_mm\n";
  const auto& w = plan.waypoints();
  for (std::size_t i = 0; i < w.size(); ++i) {
    const auto& p = w[i];
    os << i << "," << to_string(p.kind) << "," << p.layer << ","
       << (p.cell == kNoCell ? std::string() : std::to_string(p.cell)) << "," << p.tip_image_mm.x()
       << "," << p.tip_image_mm.y() << "," << p.tip_image_mm.z() << "," << p.tip_robot_mm.x() << ","
       << p.tip_robot_mm.y() << "," << p.tip_robot_mm.z() << "," << p.speed_mm_s << ","
       << p.blend_radius_mm << "," << p.virtual_force << "," << p.cut_depth_mm << ","
       << p.floor_clearance_mm << "\n";
  }
  return os.str();
}

void write_plan_files(const Plan& plan, const std::string& dir) {
  std::error_code ec;
  std::filesystem::create_directories(dir, ec);
  if (ec) throw std::runtime_error("cannot create '" + dir + "': " + ec.message());
  const std::filesystem::path d(dir);
  write_file(d / "plan.json", plan_to_json(plan));
  write_file(d / "plan.csv", plan_to_csv(plan));
  std::filesystem::remove(d / "program.script",
                          ec);  // never leave an old plan's program beside a new plan
  if (plan.verified()) write_file(d / "program.script", plan.urscript);
}

namespace {
json parse_text(const std::string& text, const std::string& source) {
  try {
    return json::parse(text);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for a number beyond double
    throw core::InvalidArgument(source + ": not valid JSON: " + e.what());
  }
}

std::string read_text(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw core::InvalidArgument(path + ": cannot open");
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

const json& member(const json& j, const char* key, const std::string& source,
                   const std::string& where, const char* what) {
  if (!j.is_object()) bad(source, where.empty() ? "(top level)" : where, "must be an object");
  const auto it = j.find(key);
  if (it == j.end())
    bad(source, where.empty() ? key : where + "." + key, std::string("missing (") + what + ")");
  return *it;
}

std::string text_field(const json& j, const std::string& source, const std::string& field) {
  if (!j.is_string()) bad(source, field, "must be a string");
  return j.get<std::string>();
}

std::size_t count_field(const json& j, const std::string& source, const std::string& field) {
  if (!j.is_number_integer() || j.get<std::int64_t>() < 0)
    bad(source, field, "must be a whole number >= 0");
  return j.get<std::size_t>();
}

Eigen::Vector3d vec3(const json& j, const std::string& source, const std::string& field) {
  if (!j.is_array() || j.size() != 3) bad(source, field, "must be [x, y, z]");
  return {number(j[0], source, field + "[0]"), number(j[1], source, field + "[1]"),
          number(j[2], source, field + "[2]")};
}
}  // namespace

RegistrationInput registration_from_json(const std::string& text, const std::string& source,
                                         std::int64_t default_stamp_ns,
                                         const std::string& default_id) {
  const json j = parse_text(text, source);
  if (!j.is_object()) bad(source, "(top level)", "must be an object");
  RegistrationInput r;
  const auto& T = member(j, "T_robot_image", source, "", "4 rows of 4 numbers");
  if (!T.is_array() || T.size() != 4) bad(source, "T_robot_image", "must be 4 rows of 4 numbers");
  for (int row = 0; row < 4; ++row) {
    if (!T[row].is_array() || T[row].size() != 4)
      bad(source, "T_robot_image[" + std::to_string(row) + "]", "must be 4 numbers");
    for (int c = 0; c < 4; ++c)
      r.T_robot_image(row, c) =
          number(T[row][c], source,
                 "T_robot_image[" + std::to_string(row) + "][" + std::to_string(c) + "]");
  }
  r.registration_id = j.contains("registration_id")
                          ? text_field(j.at("registration_id"), source, "registration_id")
                          : default_id;
  if (j.contains("valid")) {
    if (!j.at("valid").is_boolean()) bad(source, "valid", "must be true or false");
    r.valid = j.at("valid").get<bool>();
  } else {
    r.valid = true;
  }
  if (j.contains("stamp_unix_s")) {
    const double s = number(j.at("stamp_unix_s"), source, "stamp_unix_s");
    // int64 nanoseconds reach the year 2262; anything outside is not a time stamp.
    if (!(s >= 0.0 && s < 9.2e9))
      bad(source, "stamp_unix_s", "must be seconds since 1970 (0 to 9.2e9)");
    r.stamp_ns = static_cast<std::int64_t>(s * 1e9);
  } else {
    r.stamp_ns = default_stamp_ns;
  }
  for (const char* f : {"fre_image_tracker_mm", "fre_tracker_robot_mm", "predicted_tre_mm"}) {
    if (!j.contains(f)) continue;
    const double v = number(j.at(f), source, f);
    if (std::string(f) == "fre_image_tracker_mm")
      r.fre_image_tracker_mm = v;
    else if (std::string(f) == "fre_tracker_robot_mm")
      r.fre_tracker_robot_mm = v;
    else
      r.predicted_tre_mm = v;
  }
  return r;
}

RegistrationInput load_registration_json(const std::string& path) {
  const std::string text = read_text(path);
  // Without stamp_unix_s the file's modification time is the registration's time.
  std::error_code ec;
  const auto ft = std::filesystem::last_write_time(path, ec);
  std::int64_t stamp_ns = 0;
  if (!ec) {
    const auto sys = std::chrono::time_point_cast<std::chrono::nanoseconds>(
        ft - decltype(ft)::clock::now() + std::chrono::system_clock::now());
    stamp_ns = sys.time_since_epoch().count();
  }
  return registration_from_json(text, path, stamp_ns, std::filesystem::path(path).stem().string());
}

PlanSummary plan_summary_from_json(const std::string& text, const std::string& source) {
  const json j = parse_text(text, source);
  PlanSummary p;
  p.plan_hash =
      text_field(member(j, "plan_hash", source, "", "the plan's hash"), source, "plan_hash");
  p.waypoint_count =
      count_field(member(j, "waypoint_count", source, "", "a count"), source, "waypoint_count");
  const json& layers = member(j, "layers", source, "", "an object with count");
  p.layer_count =
      count_field(member(layers, "count", source, "layers", "a count"), source, "layers.count");
  const json& o = member(j, "options", source, "", "the planner options");
  auto opt = [&](const char* key) {
    return number(member(o, key, source, "options", "a number"), source,
                  std::string("options.") + key);
  };
  p.margin_mm = opt("margin_mm");
  p.layer_thickness_mm = opt("layer_thickness_mm");
  p.burr_radius_mm = opt("burr_radius_mm");
  p.c_m = opt("c_m");
  p.v_min_mm_s = opt("v_min_mm_s");
  p.v_max_mm_s = opt("v_max_mm_s");
  p.velocity_mode = text_field(member(o, "velocity_mode", source, "options", "constant or image"),
                               source, "options.velocity_mode");
  const json& wps = member(j, "waypoints", source, "", "an array of waypoints");
  if (!wps.is_array()) bad(source, "waypoints", "must be an array");
  if (wps.size() != p.waypoint_count) {
    bad(source, "waypoints",
        "holds " + std::to_string(wps.size()) + " waypoints, waypoint_count says " +
            std::to_string(p.waypoint_count));
  }
  for (std::size_t i = 0; i < wps.size(); ++i) {
    const std::string where = "waypoints[" + std::to_string(i) + "]";
    const std::string kind = text_field(
        member(wps[i], "kind", source, where, "cut, transit or retract"), source, where + ".kind");
    if (kind != "cut" && kind != "transit" && kind != "retract")
      bad(source, where + ".kind", "must be cut, transit or retract, not '" + kind + "'");
    const Eigen::Vector3d tip = vec3(member(wps[i], "tip_image_mm", source, where, "[x, y, z]"),
                                     source, where + ".tip_image_mm");
    if (kind == "cut") p.cut_tips_image_mm.push_back(tip);
  }
  return p;
}

PlanSummary load_plan_summary(const std::string& path) {
  return plan_summary_from_json(read_text(path), path);
}

CalibratedTcp load_tcp_offset_json(const std::string& path) {
  const json j = read_json(path);
  if (!j.is_object() || !j.contains("t_tool_tip_mm"))
    bad(path, "t_tool_tip_mm", "missing ([x, y, z] in the flange frame)");
  const auto& t = j.at("t_tool_tip_mm");
  if (!t.is_array() || t.size() != 3) bad(path, "t_tool_tip_mm", "must be [x, y, z]");
  CalibratedTcp out;
  out.point_flange_mm = {number(t[0], path, "t_tool_tip_mm[0]"),
                         number(t[1], path, "t_tool_tip_mm[1]"),
                         number(t[2], path, "t_tool_tip_mm[2]")};
  if (j.contains("point")) {
    if (!j.at("point").is_string()) bad(path, "point", "must be \"ball_centre\" or \"ball_edge\"");
    try {
      out.point = parse_calibrated_point(j.at("point").get<std::string>());
    } catch (const core::InvalidArgument& e) {
      bad(path, "point", e.what());
    }
  }
  return out;
}

}  // namespace lamina::planner
