#include "lamina/registration/command.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <fstream>
#include <sstream>

#include "lamina/imaging/phantom.hpp"
#include "lamina/registration/chain.hpp"
#include "lamina/registration/errors.hpp"
#include "lamina/registration/fiducials.hpp"
#include "lamina/registration/icp.hpp"
#include "lamina/registration/pivot.hpp"
#include "lamina/registration/quality.hpp"
#include "lamina/registration/rigid.hpp"

namespace lamina::registration {

namespace {

using nlohmann::json;

// --- Reading, with the field path in every error ------------------------------------------

json read_json_file(const std::string& path, const std::string& field) {
  std::ifstream in(path);
  if (!in) throw RegistrationError(field, "cannot open '" + path + "'");
  try {
    return json::parse(in);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for a number beyond double
    throw RegistrationError(field,
                            "'" + path + "' is not valid JSON (" + std::string(e.what()) + ")");
  }
}

const json& member(const json& j, const std::string& key, const std::string& path) {
  if (!j.is_object())
    throw RegistrationError(path.empty() ? "input" : path, "must be a JSON object");
  const auto it = j.find(key);
  if (it == j.end())
    throw RegistrationError(path.empty() ? key : path + "." + key, "is required but missing");
  return *it;
}

std::string join(const std::string& path, const std::string& key) {
  return path.empty() ? key : path + "." + key;
}

double number(const json& j, const std::string& field) {
  // JSON has no NaN; a null (what many writers emit for NaN) or a string is refused here.
  if (!j.is_number()) throw RegistrationError(field, "must be a number, got " + j.dump());
  const double v = j.get<double>();
  if (!std::isfinite(v)) throw RegistrationError(field, "must be finite");
  return v;
}

double optional_number(const json& j, const std::string& key, double fallback,
                       const std::string& path) {
  if (!j.is_object() || !j.contains(key)) return fallback;
  return number(j.at(key), join(path, key));
}

Eigen::Vector3d vec3(const json& j, const std::string& field) {
  if (!j.is_array() || j.size() != 3)
    throw RegistrationError(field, "must be an array of 3 numbers");
  return {number(j[0], field + "[0]"), number(j[1], field + "[1]"), number(j[2], field + "[2]")};
}

Points points(const json& j, const std::string& field) {
  if (!j.is_array()) throw RegistrationError(field, "must be an array of [x, y, z] points");
  Points out;
  for (std::size_t k = 0; k < j.size(); ++k)
    out.push_back(vec3(j[k], field + "[" + std::to_string(k) + "]"));
  return out;
}

Eigen::Matrix4d mat4(const json& j, const std::string& field) {
  if (!j.is_array() || j.size() != 4)
    throw RegistrationError(field, "must be 4 rows of 4 numbers (row-major)");
  Eigen::Matrix4d m;
  for (int r = 0; r < 4; ++r) {
    const auto& row = j[static_cast<std::size_t>(r)];
    const std::string rf = field + "[" + std::to_string(r) + "]";
    if (!row.is_array() || row.size() != 4)
      throw RegistrationError(rf, "must be a row of 4 numbers");
    for (int c = 0; c < 4; ++c)
      m(r, c) = number(row[static_cast<std::size_t>(c)], rf + "[" + std::to_string(c) + "]");
  }
  return m;
}

Eigen::Isometry3d rigid(const json& j, const std::string& field) {
  return checked_rigid(mat4(j, field), field);
}

Eigen::Matrix3d rotation_of(const json& pose, const std::string& path) {
  if (pose.contains("rotation_vector_rad")) {
    const Eigen::Vector3d u = vec3(pose.at("rotation_vector_rad"), path + ".rotation_vector_rad");
    const double angle = u.norm();
    return angle > 0.0 ? Eigen::AngleAxisd(angle, u / angle).toRotationMatrix()
                       : Eigen::Matrix3d::Identity();
  }
  if (pose.contains("quaternion_wxyz")) {
    const auto& q = pose.at("quaternion_wxyz");
    const std::string f = path + ".quaternion_wxyz";
    if (!q.is_array() || q.size() != 4)
      throw RegistrationError(f, "must be an array of 4 numbers (w, x, y, z)");
    const std::array<double, 4> wxyz{number(q[0], f + "[0]"), number(q[1], f + "[1]"),
                                     number(q[2], f + "[2]"), number(q[3], f + "[3]")};
    return isometry_from_pose(Eigen::Vector3d::Zero(), wxyz, f).linear();
  }
  if (pose.contains("rotation")) {
    const auto& r = pose.at("rotation");
    const std::string f = path + ".rotation";
    if (!r.is_array() || r.size() != 3) throw RegistrationError(f, "must be 3 rows of 3 numbers");
    Eigen::Matrix3d R;
    for (int a = 0; a < 3; ++a)
      R.row(a) =
          vec3(r[static_cast<std::size_t>(a)], f + "[" + std::to_string(a) + "]").transpose();
    return R;
  }
  throw RegistrationError(path,
                          "needs an orientation: rotation_vector_rad, quaternion_wxyz or rotation");
}

// --- Writing -------------------------------------------------------------------------------

json to_json(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

json to_json(const Eigen::Isometry3d& T) {
  json rows = json::array();
  for (int r = 0; r < 4; ++r)
    rows.push_back({T.matrix()(r, 0), T.matrix()(r, 1), T.matrix()(r, 2), T.matrix()(r, 3)});
  return rows;
}

json pivot_json(const PivotCalibration& c) {
  return {{"method", to_string(c.method)},
          {"t_tool_tip_mm", to_json(c.t_tool_tip_mm)},
          {"pivot_point_mm", to_json(c.pivot_in_ref_mm)},
          {"residual_rms_mm", c.residual_rms_mm},
          {"residuals_mm", c.residuals_mm},
          {"converged", c.converged},
          {"iterations", c.iterations}};
}

// --- Modes ---------------------------------------------------------------------------------

json run_pivot(const json& in) {
  PivotOptions options;
  if (in.contains("options")) {
    const auto& o = in.at("options");
    options.max_jaccard = optional_number(o, "max_jaccard", options.max_jaccard, "options");
    options.min_pair_angle_deg =
        optional_number(o, "min_pair_angle_deg", options.min_pair_angle_deg, "options");
    options.max_condition_number =
        optional_number(o, "max_condition_number", options.max_condition_number, "options");
    if (o.contains("jaccard_relative_to_mean")) {
      if (!o.at("jaccard_relative_to_mean").is_boolean()) {
        throw RegistrationError("options.jaccard_relative_to_mean", "must be true or false");
      }
      options.jaccard_relative_to_mean = o.at("jaccard_relative_to_mean").get<bool>();
    }
  }
  PivotMethod method = PivotMethod::kLeastSquares;
  if (in.contains("method")) {
    if (!in.at("method").is_string()) throw RegistrationError("method", "must be a string");
    method = pivot_method_from_string(in.at("method").get<std::string>());
  }
  const auto& poses_json = member(in, "poses", "");
  if (!poses_json.is_array()) throw RegistrationError("poses", "must be an array of poses");
  std::vector<ToolPoseSample> poses;
  for (std::size_t i = 0; i < poses_json.size(); ++i) {
    const std::string path = "poses[" + std::to_string(i) + "]";
    const auto& p = poses_json[i];
    if (!p.is_object()) throw RegistrationError(path, "must be an object");
    ToolPoseSample s;
    s.p_tool_in_ref_mm = vec3(member(p, "position_mm", path), path + ".position_mm");
    s.R_ref_tool = rotation_of(p, path);
    poses.push_back(s);
  }
  const PivotCalibration chosen = calibrate_pivot(poses, method, options);
  const PivotMethod other_method = method == PivotMethod::kLeastSquares
                                       ? PivotMethod::kSphereIteration
                                       : PivotMethod::kLeastSquares;
  json out = pivot_json(chosen);
  out["mode"] = "pivot";
  out["tool_id"] = in.value("tool_id", std::string("tool"));
  out["reference_frame"] = in.value("reference_frame", std::string("R"));
  out["pose_count"] = poses.size();
  out["condition_number"] = chosen.diversity.condition_number;
  out["max_jaccard"] = chosen.diversity.max_jaccard;
  out["jaccard_relative_to_mean"] = options.jaccard_relative_to_mean;
  out["min_pair_angle_deg"] = chosen.diversity.min_pair_angle_deg;
  // The other method for comparison; its refusal (e.g. co-circular positions for the sphere
  // iteration) is reported, not fatal.
  try {
    const PivotCalibration other = calibrate_pivot(poses, other_method, options);
    out["comparison"] = pivot_json(other);
    out["comparison"]["tip_difference_mm"] = (other.t_tool_tip_mm - chosen.t_tool_tip_mm).norm();
  } catch (const RegistrationError& e) {
    out["comparison"] = {{"method", to_string(other_method)}, {"error", e.what()}};
  }
  return out;
}

json run_fiducials(const RegisterCommand& cmd) {
  json config = json::object();
  if (!cmd.config.empty()) config = read_json_file(cmd.config, "config");
  if (!config.is_object()) throw RegistrationError("config", "must be a JSON object");
  Points model;
  if (config.contains("block_model_mm")) {
    model = points(config.at("block_model_mm"), "block_model_mm");
  } else {
    // The Lamina registration block (six balls, three layers, coordinates in M_R): the design
    // the phantom is built from.
    const auto balls = imaging::PhantomModel().ball_centres_marker_mm();
    model.assign(balls.begin(), balls.end());
  }
  FiducialDetectionOptions detection;
  detection.threshold_hu = optional_number(config, "threshold_hu", detection.threshold_hu, "");
  detection.max_volume_mm3 =
      optional_number(config, "max_volume_mm3", detection.max_volume_mm3, "");
  detection.max_radius_mm = optional_number(config, "max_radius_mm", detection.max_radius_mm, "");
  detection.window_radius_mm =
      optional_number(config, "window_radius_mm", detection.window_radius_mm, "");
  FiducialMatchOptions matching;
  matching.distance_tolerance_mm =
      optional_number(config, "distance_tolerance_mm", matching.distance_tolerance_mm, "");
  matching.max_fit_rms_mm = optional_number(config, "max_fit_rms_mm", matching.max_fit_rms_mm, "");
  if (!cmd.load_volume) throw RegistrationError("volume", "no volume loader available");
  imaging::Volume volume = [&] {
    try {
      return cmd.load_volume(cmd.input);
    } catch (const RegistrationError&) {
      throw;
    } catch (const std::exception& e) {
      throw RegistrationError("volume", "cannot load '" + cmd.input + "': " + e.what());
    }
  }();
  const LocatedFiducials found = locate_block_fiducials(volume, model, detection, matching);
  json out;
  out["mode"] = "fiducials";
  out["frame"] = "I";
  out["volume"] = cmd.input;
  json fiducials = json::array();
  for (std::size_t k = 0; k < model.size(); ++k) {
    fiducials.push_back({{"id", k},
                         {"position_mm", to_json(found.match.image_mm[k])},
                         {"residual_mm", found.match.fit.residuals_mm[k]}});
  }
  out["fiducials"] = fiducials;
  out["T_image_markerR"] = to_json(found.match.fit.T_target_source);
  out["fit_rms_mm"] = found.match.fit.fre_mm;
  out["second_best_rms_mm"] = found.match.second_best_rms_mm;
  json candidates = json::array();
  for (const auto& c : found.detection.candidates) {
    candidates.push_back({{"position_mm", to_json(c.position_image_mm)},
                          {"voxel_count", c.voxel_count},
                          {"volume_mm3", c.volume_mm3},
                          {"peak_hu", c.peak_hu},
                          {"background_hu", c.background_hu}});
  }
  out["candidates"] = candidates;
  json rejected = json::array();
  for (const auto& r : found.detection.rejected) {
    rejected.push_back({{"centroid_mm", to_json(r.centroid_image_mm)},
                        {"voxel_count", r.voxel_count},
                        {"reason", r.reason}});
  }
  out["rejected_component_count"] = found.detection.rejected.size();
  if (rejected.size() <= 20) out["rejected"] = rejected;
  return out;
}

json run_paired(const json& in) {
  const Points source = points(member(in, "source_points_mm", ""), "source_points_mm");
  const Points target = points(member(in, "target_points_mm", ""), "target_points_mm");
  const std::string source_frame = in.value("source_frame", std::string("source"));
  const std::string target_frame = in.value("target_frame", std::string("target"));
  const std::string correspondence = in.value("correspondence", std::string("known"));
  json out;
  out["mode"] = "paired";
  out["source_frame"] = source_frame;
  out["target_frame"] = target_frame;
  out["correspondence"] = correspondence;
  Eigen::Isometry3d T;
  if (correspondence == "known") {
    const PairedRegistration reg = register_paired_points(source, target);
    T = reg.T_target_source;
    out["residuals_mm"] = reg.residuals_mm;
    out["fre_mm"] = reg.fre_mm;
  } else if (correspondence == "unknown") {
    const Eigen::Isometry3d initial =
        in.contains("initial") ? rigid(in.at("initial"), "initial") : Eigen::Isometry3d::Identity();
    IcpOptions options;
    options.max_correspondence_distance_mm = optional_number(
        in, "max_correspondence_distance_mm", options.max_correspondence_distance_mm, "");
    const IcpResult icp = icp_register(source, target, initial, options);
    T = icp.T_target_source;
    out["rms_closest_point_mm"] = icp.rms_closest_point_mm;
    out["converged"] = icp.converged;
  } else {
    throw RegistrationError("correspondence",
                            "must be \"known\" or \"unknown\", got \"" + correspondence + "\"");
  }
  out["T_target_source"] = to_json(T);
  out["T_" + target_frame + "_" + source_frame] = to_json(T);
  if (in.contains("fle_mm")) {
    const double fle = number(in.at("fle_mm"), "fle_mm");
    out["fle_mm"] = fle;
    out["expected_fre_rms_mm"] = expected_fre_rms_mm(source.size(), fle);
    out["expected_fre_mean_mm"] = expected_fre_mean_mm(source.size(), fle);
    if (in.contains("target_mm")) {
      const Eigen::Vector3d target_point = vec3(in.at("target_mm"), "target_mm");
      const TrePrediction tre = predict_tre(source, target_point, fle);
      out["target_mm"] = to_json(target_point);
      out["target_in_target_frame_mm"] = to_json(T * target_point);
      out["predicted_tre_mm"] = tre.tre_rms_mm;
    }
  }
  return out;
}

json run_chain(const json& in) {
  const Eigen::Isometry3d T_robot_tracker =
      rigid(member(in, "T_robot_tracker", ""), "T_robot_tracker");
  const Eigen::Isometry3d T_tracker_image =
      rigid(member(in, "T_tracker_image", ""), "T_tracker_image");
  const Eigen::Isometry3d T_robot_image = chain_robot_image(T_robot_tracker, T_tracker_image);
  json out{{"mode", "chain"}, {"T_robot_image", to_json(T_robot_image)}};
  if (in.contains("target_image_mm")) {
    const Eigen::Vector3d p_image = vec3(in.at("target_image_mm"), "target_image_mm");
    out["target_image_mm"] = to_json(p_image);
    out["target_robot_mm"] = to_json(T_robot_image * p_image);
  }
  return out;
}

}  // namespace

int run_register_command(const RegisterCommand& command, std::ostream& out, std::ostream& err) {
  try {
    json result;
    if (command.mode == "fiducials") {
      result = run_fiducials(command);
    } else if (command.mode == "pivot" || command.mode == "paired" || command.mode == "chain") {
      const json in = read_json_file(command.input, "input");
      if (!in.is_object()) throw RegistrationError("input", "must be a JSON object");
      result = command.mode == "pivot"    ? run_pivot(in)
               : command.mode == "paired" ? run_paired(in)
                                          : run_chain(in);
    } else {
      throw RegistrationError(
          "mode", "must be pivot, fiducials, paired or chain, got \"" + command.mode + "\"");
    }
    out << result.dump(2) << "\n";
    return 0;
  } catch (const RegistrationError& e) {
    err << "error: " << e.what() << "\n";
    return 2;
  } catch (const json::exception& e) {
    // A field of the wrong JSON type that a get<> met before our own checks.
    err << "error: input: " << e.what() << "\n";
    return 2;
  } catch (const std::exception& e) {
    err << "error: " << e.what() << "\n";
    return 1;
  }
}

}  // namespace lamina::registration
