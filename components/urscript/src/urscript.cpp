#include "lamina/urscript/urscript.hpp"

#include <Eigen/Geometry>

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

namespace lamina::urscript {

// std::to_chars: a 100,000-line program is made in milliseconds, where printf through streams
// took a quarter of a second.
void append_fixed(std::string& out, double v, int digits) {
  char buf[64];
  auto [end, ec] = std::to_chars(buf, buf + sizeof buf, v, std::chars_format::fixed, digits);
  if (ec != std::errc()) {
    out += "0";
    return;
  }
  const char* begin = buf;
  if (buf[0] == '-' && std::all_of(buf + 1, end, [](char c) { return c == '0' || c == '.'; }))
    ++begin;
  out.append(begin, static_cast<std::size_t>(end - begin));
}

namespace {

std::string fmt(double v, int digits) {
  std::string s;
  append_fixed(s, v, digits);
  return s;
}

void append_pose(std::string& out, const Eigen::Vector3d& p_m, const Eigen::Vector3d& rv) {
  out += "p[";
  const double values[6] = {p_m.x(), p_m.y(), p_m.z(), rv.x(), rv.y(), rv.z()};
  for (int i = 0; i < 6; ++i) {
    if (i) out += ',';
    append_fixed(out, values[i], 6);
  }
  out += ']';
}

std::string pose_text(const Eigen::Vector3d& p_m, const Eigen::Vector3d& rv) {
  std::string s;
  append_pose(s, p_m, rv);
  return s;
}

bool valid_name(const std::string& n) {
  if (n.empty() || !(std::isalpha(static_cast<unsigned char>(n[0])) || n[0] == '_')) return false;
  return std::all_of(n.begin(), n.end(), [](char c) {
    return std::isalnum(static_cast<unsigned char>(c)) || c == '_';
  });
}

}  // namespace

Eigen::Vector3d tool_rotvec_pointing_down(const Eigen::Vector3d& up_robot) {
  if (!up_robot.allFinite() || up_robot.norm() < 1e-9)
    throw ScriptError("up direction must be a finite non-zero vector");
  const Eigen::Vector3d target = -up_robot.normalized();
  const Eigen::Quaterniond q = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), target);
  const Eigen::AngleAxisd aa(q);
  return aa.axis() * aa.angle();
}

std::string generate_program(const std::vector<ScriptWaypoint>& waypoints,
                             const ProgramOptions& o) {
  if (waypoints.empty()) throw ScriptError("cannot make a program from an empty path");
  if (!valid_name(o.name))
    throw ScriptError("program name '" + o.name + "' is not a URScript identifier");
  if (!(o.acceleration_m_s2 > 0) || !std::isfinite(o.acceleration_m_s2))
    throw ScriptError("acceleration must be > 0");
  if (!o.tcp_offset_mm.allFinite() || !o.tool_rotvec_rad.allFinite())
    throw ScriptError("non-finite TCP offset or tool orientation");
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    const auto& w = waypoints[i];
    if (!w.tip_robot_mm.allFinite() || !std::isfinite(w.speed_mm_s) ||
        !std::isfinite(w.blend_radius_mm) || !std::isfinite(w.dwell_s) ||
        (w.tool_rotvec_rad && !w.tool_rotvec_rad->allFinite())) {
      throw ScriptError("waypoint " + std::to_string(i) + " has a non-finite value");
    }
    if (w.speed_mm_s <= 0)
      throw ScriptError("waypoint " + std::to_string(i) + ": speed_mm_s must be > 0, got " +
                        std::to_string(w.speed_mm_s));
    if (w.blend_radius_mm < 0)
      throw ScriptError("waypoint " + std::to_string(i) + ": negative blend radius");
    if (w.dwell_s < 0 || w.dwell_s > 600)
      throw ScriptError("waypoint " + std::to_string(i) + ": dwell_s must be in [0, 600] s");
  }
  std::string os;
  os.reserve(64 + waypoints.size() * (o.progress_markers ? 120 : 90));
  os += "def " + o.name + "():\n";
  os += "  set_tcp(" + pose_text(o.tcp_offset_mm / 1000.0, Eigen::Vector3d::Zero()) + ")\n";
  if (o.progress_markers)
    os += "  textmsg(\"lamina:start:" + std::to_string(waypoints.size()) + "\")\n";
  const std::string a = fmt(o.acceleration_m_s2, 4);
  for (std::size_t i = 0; i < waypoints.size(); ++i) {
    const auto& w = waypoints[i];
    double r_mm = w.blend_radius_mm;
    if (i + 1 == waypoints.size() || w.dwell_s > 0) {
      r_mm = 0;
    } else {
      const double next_len = (waypoints[i + 1].tip_robot_mm - w.tip_robot_mm).norm();
      const double prev_len =
          i > 0 ? (w.tip_robot_mm - waypoints[i - 1].tip_robot_mm).norm() : next_len;
      r_mm = std::min(r_mm, 0.49 * std::min(next_len, prev_len));
    }
    if (o.progress_markers) {
      os += "  textmsg(\"lamina:wp:";
      os += std::to_string(i);
      os += "\")\n";
    }
    os += "  movel(";
    append_pose(os, w.tip_robot_mm / 1000.0, w.tool_rotvec_rad.value_or(o.tool_rotvec_rad));
    os += ", a=";
    os += a;
    os += ", v=";
    append_fixed(os, w.speed_mm_s / 1000.0, 6);
    os += ", r=";
    append_fixed(os, r_mm / 1000.0, 6);
    os += ")\n";
    if (w.dwell_s > 0) {
      // A blend into a dwell is meaningless: the arm must stand still at the station.
      os += "  sleep(";
      append_fixed(os, w.dwell_s, 3);
      os += ")\n";
    }
  }
  if (o.progress_markers) os += "  textmsg(\"lamina:done\")\n";
  os += "end\n";
  return os;
}

// ---------------------------------------------------------------------------------------------
namespace {

struct Arg {
  std::string key;  // empty for positional
  enum Kind { kNumber, kPose, kString } kind = kNumber;
  double number = 0;
  Pose pose;
  std::string text;
};

[[noreturn]] void fail(int line, const std::string& what) {
  throw ScriptError("line " + std::to_string(line) + ": " + what);
}

std::string trim(const std::string& s) {
  std::size_t b = 0, e = s.size();
  while (b < e && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
  while (e > b && std::isspace(static_cast<unsigned char>(s[e - 1]))) --e;
  return s.substr(b, e - b);
}

double parse_number(const std::string& s, int line) {
  const std::string t = trim(s);
  if (t.empty()) fail(line, "empty number");
  char* end = nullptr;
  const double v = std::strtod(t.c_str(), &end);
  if (end != t.c_str() + t.size() || !std::isfinite(v))
    fail(line, "'" + t + "' is not a finite number");
  return v;
}

// Splits at top-level commas (not inside [] or "").
std::vector<std::string> split_args(const std::string& s, int line) {
  std::vector<std::string> out;
  int depth = 0;
  bool in_string = false;
  std::string cur;
  for (char c : s) {
    if (in_string) {
      cur += c;
      if (c == '"') in_string = false;
      continue;
    }
    if (c == '"') in_string = true;
    if (c == '[') ++depth;
    if (c == ']') --depth;
    if (depth < 0) fail(line, "unbalanced ']'");
    if (c == ',' && depth == 0) {
      out.push_back(trim(cur));
      cur.clear();
      continue;
    }
    cur += c;
  }
  if (in_string) fail(line, "unterminated string");
  if (depth != 0) fail(line, "unbalanced '['");
  if (!trim(cur).empty() || !out.empty()) out.push_back(trim(cur));
  return out;
}

Arg parse_arg(const std::string& text, int line) {
  Arg a;
  std::string v = text;
  const auto eq = text.find('=');
  if (eq != std::string::npos && text.find('"') > eq && text.find('[') > eq) {
    a.key = trim(text.substr(0, eq));
    v = trim(text.substr(eq + 1));
    if (!valid_name(a.key)) fail(line, "bad keyword argument '" + a.key + "'");
  }
  if (v.size() >= 2 && v.front() == '"' && v.back() == '"') {
    a.kind = Arg::kString;
    a.text = v.substr(1, v.size() - 2);
    return a;
  }
  if (v.size() >= 3 && v[0] == 'p' && v[1] == '[' && v.back() == ']') {
    const auto parts = split_args(v.substr(2, v.size() - 3), line);
    if (parts.size() != 6)
      fail(line, "a pose needs 6 numbers, got " + std::to_string(parts.size()));
    a.kind = Arg::kPose;
    for (int i = 0; i < 3; ++i)
      a.pose.position_m[i] = parse_number(parts[static_cast<std::size_t>(i)], line);
    for (int i = 0; i < 3; ++i)
      a.pose.rotvec_rad[i] = parse_number(parts[static_cast<std::size_t>(i + 3)], line);
    return a;
  }
  a.kind = Arg::kNumber;
  a.number = parse_number(v, line);
  return a;
}

// Binds positional and keyword arguments to the parameter names of a function.
std::vector<const Arg*> bind(const std::vector<Arg>& args, const std::vector<std::string>& names,
                             int line, const std::string& fn) {
  std::vector<const Arg*> bound(names.size(), nullptr);
  bool seen_key = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    std::size_t slot = i;
    if (!args[i].key.empty()) {
      seen_key = true;
      const auto it = std::find(names.begin(), names.end(), args[i].key);
      if (it == names.end()) fail(line, fn + "() has no parameter '" + args[i].key + "'");
      slot = static_cast<std::size_t>(it - names.begin());
    } else if (seen_key) {
      fail(line, fn + "(): positional argument after a keyword argument");
    }
    if (slot >= names.size())
      fail(line, fn + "() takes at most " + std::to_string(names.size()) + " arguments");
    if (bound[slot]) fail(line, fn + "(): parameter '" + names[slot] + "' given twice");
    bound[slot] = &args[i];
  }
  return bound;
}

double number_arg(const Arg* a, double fallback, int line, const std::string& what) {
  if (!a) return fallback;
  if (a->kind != Arg::kNumber) fail(line, what + " must be a number");
  return a->number;
}

Statement parse_statement(const std::string& text, int line) {
  const auto open = text.find('(');
  if (open == std::string::npos || text.back() != ')')
    fail(line, "expected a function call, got '" + text + "'");
  const std::string fn = trim(text.substr(0, open));
  std::vector<Arg> args;
  for (const auto& s : split_args(text.substr(open + 1, text.size() - open - 2), line)) {
    if (s.empty()) fail(line, "empty argument");
    args.push_back(parse_arg(s, line));
  }
  if (fn == "movel") {
    const auto b = bind(args, {"pose", "a", "v", "t", "r"}, line, fn);
    if (!b[0] || b[0]->kind != Arg::kPose)
      fail(line, "movel() needs a pose p[...] (joint targets are not in the subset)");
    if (b[3]) fail(line, "movel(t=...) is not in the subset");
    MoveL m;
    m.target = b[0]->pose;
    m.a_m_s2 = number_arg(b[1], m.a_m_s2, line, "a");
    m.v_m_s = number_arg(b[2], m.v_m_s, line, "v");
    m.r_m = number_arg(b[4], m.r_m, line, "r");
    if (m.a_m_s2 <= 0 || m.v_m_s <= 0 || m.r_m < 0)
      fail(line, "movel() needs a > 0, v > 0, r >= 0");
    return m;
  }
  if (fn == "stopl") {
    const auto b = bind(args, {"a", "aRot"}, line, fn);
    if (!b[0]) fail(line, "stopl() needs the deceleration a");
    StopL s;
    s.a_m_s2 = number_arg(b[0], 0, line, "a");
    if (s.a_m_s2 <= 0) fail(line, "stopl() needs a > 0");
    return s;
  }
  if (fn == "set_tcp") {
    const auto b = bind(args, {"pose"}, line, fn);
    if (!b[0] || b[0]->kind != Arg::kPose) fail(line, "set_tcp() needs a pose p[...]");
    return SetTcp{b[0]->pose};
  }
  if (fn == "textmsg") {
    if (args.empty() || args.size() > 2) fail(line, "textmsg() takes one or two arguments");
    TextMsg t;
    for (const auto& a : args) {
      if (!a.key.empty()) fail(line, "textmsg() takes positional arguments");
      if (a.kind == Arg::kString) {
        t.text += a.text;
      } else if (a.kind == Arg::kNumber) {
        std::ostringstream os;
        os << a.number;
        t.text += os.str();
      } else {
        fail(line, "textmsg() of a pose is not in the subset");
      }
    }
    return t;
  }
  if (fn == "sleep") {
    const auto b = bind(args, {"t"}, line, fn);
    const double t = number_arg(b[0], -1, line, "t");
    if (t < 0) fail(line, "sleep() needs t >= 0");
    return Sleep{t};
  }
  fail(line, "'" + fn + "' is not in the supported URScript subset");
}

}  // namespace

Program parse_program(const std::string& text) {
  Program p;
  std::istringstream in(text);
  std::string raw;
  int line = 0;
  bool in_def = false, ended = false;
  while (std::getline(in, raw)) {
    ++line;
    if (!raw.empty() && raw.back() == '\r') raw.pop_back();
    const std::string t = trim(raw);
    if (t.empty() || t[0] == '#') continue;
    if (ended) fail(line, "text after 'end'");
    if (t.rfind("def ", 0) == 0) {
      if (in_def || !p.statements.empty()) fail(line, "'def' must open the program");
      if (raw[0] != 'd') fail(line, "'def' must start in column 1");
      const std::string rest = trim(t.substr(4));
      if (rest.size() < 4 || rest.compare(rest.size() - 3, 3, "():") != 0)
        fail(line, "expected 'def name():'");
      p.name = rest.substr(0, rest.size() - 3);
      if (!valid_name(p.name)) fail(line, "bad program name '" + p.name + "'");
      p.is_def = in_def = true;
      continue;
    }
    if (t.rfind("sec ", 0) == 0) fail(line, "secondary programs are not in the subset");
    if (t == "end") {
      if (!in_def) fail(line, "'end' without 'def'");
      if (raw[0] != 'e') fail(line, "'end' must start in column 1");
      in_def = false;
      ended = true;
      continue;
    }
    if (in_def && !std::isspace(static_cast<unsigned char>(raw[0])))
      fail(line, "program lines must be indented");
    p.statements.push_back(parse_statement(t, line));
  }
  if (in_def) fail(line, "program '" + p.name + "' has no 'end'");
  if (p.statements.empty() && !p.is_def) throw ScriptError("empty script");
  return p;
}

std::vector<MoveL> movel_targets(const Program& program) {
  std::vector<MoveL> out;
  for (const auto& s : program.statements) {
    if (const auto* m = std::get_if<MoveL>(&s)) out.push_back(*m);
  }
  return out;
}

}  // namespace lamina::urscript
