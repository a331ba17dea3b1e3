#include <gtest/gtest.h>

#include "lamina/urscript/urscript.hpp"

namespace s = lamina::urscript;

namespace {
std::vector<s::ScriptWaypoint> path() {
  std::vector<s::ScriptWaypoint> w(3);
  w[0].tip_robot_mm = {400.0, -20.0, 35.0};
  w[0].speed_mm_s = 2.0;
  w[0].blend_radius_mm = 0.5;
  w[1].tip_robot_mm = {410.0, -20.0, 35.0};
  w[1].speed_mm_s = 1.5;
  w[1].blend_radius_mm = 20.0;  // larger than its segments: reduced
  w[2].tip_robot_mm = {410.0, -10.0, 34.5};
  w[2].speed_mm_s = 1.0;
  w[2].blend_radius_mm = 1.0;  // last: forced to 0
  return w;
}
}  // namespace

TEST(UrScript, ProgramHasTheDocumentedShapeAndUnits) {
  s::ProgramOptions o;
  o.tcp_offset_mm = {0.0, 0.0, 152.5};
  o.tool_rotvec_rad = {0.0, 3.141593, 0.0};
  const std::string text = s::generate_program(path(), o);
  EXPECT_EQ(text,
            "def lamina_grind():\n"
            "  set_tcp(p[0.000000,0.000000,0.152500,0.000000,0.000000,0.000000])\n"
            "  textmsg(\"lamina:start:3\")\n"
            "  textmsg(\"lamina:wp:0\")\n"
            "  movel(p[0.400000,-0.020000,0.035000,0.000000,3.141593,0.000000], a=0.5000, "
            "v=0.002000, r=0.000500)\n"
            "  textmsg(\"lamina:wp:1\")\n"
            "  movel(p[0.410000,-0.020000,0.035000,0.000000,3.141593,0.000000], a=0.5000, "
            "v=0.001500, r=0.004900)\n"
            "  textmsg(\"lamina:wp:2\")\n"
            "  movel(p[0.410000,-0.010000,0.034500,0.000000,3.141593,0.000000], a=0.5000, "
            "v=0.001000, r=0.000000)\n"
            "  textmsg(\"lamina:done\")\n"
            "end\n");
  EXPECT_EQ(text, s::generate_program(path(), o)) << "same path, same bytes";
}

TEST(UrScript, GeneratedProgramParsesBack) {
  const auto prog = s::parse_program(s::generate_program(path(), {}));
  EXPECT_TRUE(prog.is_def);
  EXPECT_EQ(prog.name, "lamina_grind");
  const auto moves = s::movel_targets(prog);
  ASSERT_EQ(moves.size(), 3u);
  EXPECT_NEAR(moves[1].target.position_m.x(), 0.410, 1e-12);
  EXPECT_NEAR(moves[0].v_m_s, 0.002, 1e-12);
  EXPECT_NEAR(moves[0].r_m, 0.0005, 1e-12);
  EXPECT_DOUBLE_EQ(moves[2].r_m, 0.0);
  ASSERT_TRUE(std::holds_alternative<s::SetTcp>(prog.statements[0]));
}

TEST(UrScript, BadPathsAreRefused) {
  auto w = path();
  w[1].speed_mm_s = 0;
  EXPECT_THROW(s::generate_program(w, {}), s::ScriptError);
  w = path();
  w[0].tip_robot_mm.x() = std::nan("");
  EXPECT_THROW(s::generate_program(w, {}), s::ScriptError);
  EXPECT_THROW(s::generate_program({}, {}), s::ScriptError);
  w = path();
  w[0].blend_radius_mm = -1;
  EXPECT_THROW(s::generate_program(w, {}), s::ScriptError);
}

TEST(UrScript, ParserAcceptsTheSubsetAndRefusesTheRest) {
  const auto bare = s::parse_program("stopl(2.5)\n");
  ASSERT_EQ(bare.statements.size(), 1u);
  EXPECT_DOUBLE_EQ(std::get<s::StopL>(bare.statements[0]).a_m_s2, 2.5);
  const auto p = s::parse_program(
      "def a():\n  movel(p[0.1,0.2,0.3,0,0,0], v=0.1, a=1.0)\n  sleep(0.5)\n  textmsg(\"x \", "
      "3)\nend\n");
  const auto& m = std::get<s::MoveL>(p.statements[0]);
  EXPECT_DOUBLE_EQ(m.v_m_s, 0.1);
  EXPECT_DOUBLE_EQ(m.a_m_s2, 1.0);
  EXPECT_DOUBLE_EQ(m.r_m, 0.0);
  EXPECT_EQ(std::get<s::TextMsg>(p.statements[2]).text, "x 3");
  EXPECT_THROW(s::parse_program("def a():\n  movej([0,0,0,0,0,0])\nend\n"), s::ScriptError);
  EXPECT_THROW(s::parse_program("def a():\n  movel(p[0,0,0])\nend\n"), s::ScriptError);
  EXPECT_THROW(s::parse_program("def a():\n  movel(p[0,0,0,0,0,0])\n"), s::ScriptError);
  EXPECT_THROW(s::parse_program("def a():\nmovel(p[0,0,0,0,0,0])\nend\n"), s::ScriptError);
  EXPECT_THROW(s::parse_program("def a():\n  movel(p[0,0,0,0,0,0], v=-1)\nend\n"), s::ScriptError);
  EXPECT_THROW(s::parse_program("\x01\x02garbage\n"), s::ScriptError);
}

TEST(UrScript, ToolPointsAgainstTheUpDirection) {
  const Eigen::Vector3d rv = s::tool_rotvec_pointing_down(Eigen::Vector3d(0, 0, 1));
  EXPECT_NEAR(rv.norm(), M_PI, 1e-9);
  EXPECT_NEAR(rv.z(), 0.0, 1e-9);
  EXPECT_NEAR(s::tool_rotvec_pointing_down(Eigen::Vector3d(0, 0, -1)).norm(), 0.0, 1e-9);
}
