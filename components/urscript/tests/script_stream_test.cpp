#include "lamina/urscript/script_stream.hpp"
#include "lamina/urscript/urscript.hpp"

#include <gtest/gtest.h>

#include <string>
#include <vector>

namespace lamina::urscript {
namespace {

TEST(ScriptStream, SplitsDefsAndBareLinesAcrossArbitraryChunks) {
  const std::string stream =
      "stopl(1.0)\r\n"
      "def lamina_grind():\n  movel(p[0.1,0.2,0.3,0,3.14,0], a=0.5, v=0.01, r=0)\nend\n"
      "\n   \n"
      "textmsg(\"x\")\n";
  for (std::size_t chunk : {1u, 2u, 7u, 1000u}) {
    ScriptStreamReader reader;
    std::vector<std::string> out;
    for (std::size_t i = 0; i < stream.size(); i += chunk) {
      ASSERT_TRUE(reader.append(std::string_view(stream).substr(i, chunk), out));
    }
    ASSERT_EQ(out.size(), 3u) << "chunk " << chunk;
    EXPECT_EQ(out[0], "stopl(1.0)\n");
    EXPECT_EQ(parse_program(out[1]).name, "lamina_grind");
    EXPECT_EQ(movel_targets(parse_program(out[1])).size(), 1u);
    EXPECT_EQ(out[2], "textmsg(\"x\")\n");
    EXPECT_FALSE(reader.inside_def());
  }
}

TEST(ScriptStream, AnUnfinishedDefIsHeldBack) {
  ScriptStreamReader reader;
  std::vector<std::string> out;
  ASSERT_TRUE(reader.append("def p():\n  stopl(1)\n", out));
  EXPECT_TRUE(out.empty());
  EXPECT_TRUE(reader.inside_def());
  // An indented end closes an inner block, not the def: only "end" in column 0 ends it.
  ASSERT_TRUE(reader.append("  end\n", out));
  EXPECT_TRUE(out.empty());
  ASSERT_TRUE(reader.append("end  \n", out));
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0], "def p():\n  stopl(1)\n  end\nend  \n");
}

TEST(ScriptStream, GarbageWithoutNewlinesIsRefusedAndCleared) {
  ScriptStreamReader reader;
  std::vector<std::string> out;
  const std::string junk(ScriptStreamReader::kMaxLineBytes + 1, 'x');
  EXPECT_FALSE(reader.append(junk, out));
  EXPECT_TRUE(out.empty());
  ASSERT_TRUE(reader.append("stopl(1)\n", out));  // cleared: the next line stands alone
  ASSERT_EQ(out.size(), 1u);
  EXPECT_EQ(out[0], "stopl(1)\n");
}

}  // namespace
}  // namespace lamina::urscript
