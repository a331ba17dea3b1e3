// The docs say what the code does: docs/TOPICS.md and every component README are checked here
// against `lamina components --ports --json`, which the executable builds from the ports each
// component declares and the parameters each type registers. A row for a port the code does
// not have, a port the docs miss, or a parameter list that drifted fails with the difference.
#include <gtest/gtest.h>

#include <fnmatch.h>

#include <cctype>
#include <chrono>
#include <fstream>
#include <map>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "process.hpp"

namespace {

using lamina::testing::ChildProcess;
using lamina::testing::read_file;
using lamina::testing::temp_dir;

struct PortRow {
  std::string direction, topic, type, profile;
  bool operator<(const PortRow& o) const {
    return std::tie(direction, topic, type, profile) <
           std::tie(o.direction, o.topic, o.type, o.profile);
  }
  bool operator==(const PortRow& o) const { return !(*this < o) && !(o < *this); }
};

void PrintTo(const PortRow& r, std::ostream* os) {
  *os << r.direction << " " << r.topic << " " << r.type << " " << r.profile;
}

std::string to_text(const std::set<PortRow>& rows) {
  std::string out;
  for (const auto& r : rows) {
    out += "  " + r.direction + " " + r.topic + " " + r.type + " " + r.profile + "\n";
  }
  return out.empty() ? "  (none)\n" : out;
}

template <class T>
std::string to_text(const std::set<T>& names) {
  std::string out;
  for (const auto& n : names) out += (out.empty() ? "" : ", ") + n;
  return "{" + out + "}";
}

// What the executable says about itself.
const nlohmann::json& code() {
  static const nlohmann::json doc = [] {
    const auto dir = temp_dir("docs_match_code");
    const auto json_path = dir + "/ports.json";
    ChildProcess p(
        {"/bin/sh", "-c",
         std::string("'") + LAMINA_EXE + "' components --ports --json > '" + json_path + "'"},
        dir + "/stderr.log");
    const auto rc = p.wait(std::chrono::seconds(60));
    if (!rc || *rc != 0) {
      ADD_FAILURE() << "lamina components --ports --json failed: " << p.log();
      return nlohmann::json::object();
    }
    return nlohmann::json::parse(read_file(json_path));
  }();
  return doc;
}

std::vector<std::string> cells(const std::string& line) {
  std::vector<std::string> out;
  std::string cell;
  for (std::size_t i = 1; i < line.size(); ++i) {
    if (line[i] == '|') {
      const auto b = cell.find_first_not_of(' ');
      const auto e = cell.find_last_not_of(' ');
      out.push_back(b == std::string::npos ? "" : cell.substr(b, e - b + 1));
      cell.clear();
    } else {
      cell += line[i];
    }
  }
  return out;
}

std::string first_backticked(const std::string& cell) {
  const auto b = cell.find('`');
  if (b == std::string::npos) return "";
  const auto e = cell.find('`', b + 1);
  return e == std::string::npos ? "" : cell.substr(b + 1, e - b - 1);
}

std::string first_word(const std::string& cell) {
  std::size_t e = 0;
  while (e < cell.size() && (std::isalnum(static_cast<unsigned char>(cell[e])) || cell[e] == '_'))
    ++e;
  return cell.substr(0, e);
}

std::string without_parentheses(const std::string& text) {
  std::string out;
  int depth = 0;
  for (char c : text) {
    if (c == '(') {
      ++depth;
    } else if (c == ')') {
      if (depth > 0) --depth;
    } else if (depth == 0) {
      out += c;
    }
  }
  return out;
}

std::vector<std::string> lines_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) out.push_back(line);
  return out;
}

// The rows of the table whose header line is exactly `header`, inside the section (## heading)
// whose title contains `section`; `found` says whether such a table exists.
std::vector<std::vector<std::string>> table_rows(const std::string& text,
                                                 const std::string& section,
                                                 const std::string& header, bool& found) {
  std::vector<std::vector<std::string>> rows;
  found = false;
  bool in_section = false, in_table = false;
  for (const auto& line : lines_of(text)) {
    if (line.rfind("## ", 0) == 0) {
      in_section = line.find(section) != std::string::npos;
      in_table = false;
      continue;
    }
    if (!in_section) continue;
    if (line == header) {
      found = true;
      in_table = true;
      continue;
    }
    if (!in_table) continue;
    if (line.rfind("|", 0) != 0) {
      in_table = false;
      continue;
    }
    if (line.rfind("|---", 0) == 0) continue;
    rows.push_back(cells(line));
  }
  return rows;
}

std::set<std::string> component_types() {
  std::set<std::string> out;
  for (const auto& c : code()["components"]) out.insert(c["type"].get<std::string>());
  return out;
}

std::set<PortRow> code_ports(const std::string& type) {
  std::set<PortRow> out;
  for (const auto& c : code()["components"]) {
    if (c["type"] != type) continue;
    for (const auto& p : c["ports"]) {
      out.insert({p["direction"], p["topic"], p["type"], p["profile"]});
    }
  }
  return out;
}

// The component types named in a writer or reader list (prose in parentheses is a note).
std::set<std::string> named_types(const std::string& text) {
  std::set<std::string> out;
  const auto known = component_types();
  const std::regex word("[A-Za-z0-9_]+");
  const auto plain = without_parentheses(text);
  for (auto it = std::sregex_iterator(plain.begin(), plain.end(), word);
       it != std::sregex_iterator(); ++it) {
    if (known.count(it->str())) out.insert(it->str());
  }
  return out;
}

TEST(DocsMatchCode, TheExecutableListsPortsAndParametersOfEveryComponent) {
  const auto& doc = code();
  ASSERT_TRUE(doc.contains("components"));
  ASSERT_GE(doc["components"].size(), 9u);
  for (const auto& c : doc["components"]) {
    EXPECT_FALSE(c["ports"].empty()) << c["type"] << " declares no port";
    EXPECT_FALSE(c["parameters"].empty()) << c["type"] << " declares no parameter";
  }
  ASSERT_EQ(doc["host_ports"].size(), 1u);
  EXPECT_EQ(doc["host_ports"][0]["topic"], "lamina/system/heartbeat");
}

TEST(DocsMatchCode, TopicsTableHasEveryTopicWithItsTypeProfileWritersAndReaders) {
  const auto text = read_file(std::string(LAMINA_SOURCE_DIR) + "/docs/TOPICS.md");
  struct Seen {
    std::set<std::string> types, profiles, writers, readers;
  };
  std::map<std::string, Seen> from_code;
  for (const auto& c : code()["components"]) {
    for (const auto& p : c["ports"]) {
      auto& s = from_code[p["topic"].get<std::string>()];
      s.types.insert(p["type"].get<std::string>());
      s.profiles.insert(p["profile"].get<std::string>());
      (p["direction"] == "out" ? s.writers : s.readers).insert(c["type"].get<std::string>());
    }
  }
  const auto& hb = code()["host_ports"][0];
  auto& heartbeat = from_code[hb["topic"].get<std::string>()];
  heartbeat.types.insert(hb["type"].get<std::string>());
  heartbeat.profiles.insert(hb["profile"].get<std::string>());
  heartbeat.writers.insert("every component (the host)");

  // The topic rows of TOPICS.md (its first table sits under the title, before any heading).
  std::vector<std::vector<std::string>> topic_rows;
  for (const auto& line : lines_of(text)) {
    if (line.rfind("| `lamina/", 0) == 0) topic_rows.push_back(cells(line));
  }
  ASSERT_FALSE(topic_rows.empty()) << "no topic rows in docs/TOPICS.md";
  std::set<std::string> documented;
  for (const auto& r : topic_rows) {
    ASSERT_EQ(r.size(), 5u) << "a TOPICS.md row needs 5 cells: " << r[0];
    const auto topic = first_backticked(r[0]);
    SCOPED_TRACE("docs/TOPICS.md row " + topic);
    EXPECT_TRUE(documented.insert(topic).second) << "topic listed twice";
    const auto it = from_code.find(topic);
    if (it == from_code.end()) {
      ADD_FAILURE() << "no component declares a port on " << topic;
      continue;
    }
    const Seen& s = it->second;
    EXPECT_EQ(s.types, std::set<std::string>{first_backticked(r[1])});
    EXPECT_EQ(s.profiles, std::set<std::string>{first_word(r[2])});
    const auto arrow = r[4].find("->");
    ASSERT_NE(arrow, std::string::npos) << "writer -> readers cell without ->";
    const auto writers_text = r[4].substr(0, arrow);
    const auto readers_text = r[4].substr(arrow + 2);
    if (topic == hb["topic"]) {
      EXPECT_NE(writers_text.find("every component"), std::string::npos);
    } else {
      EXPECT_EQ(named_types(writers_text), s.writers)
          << "writers in the docs " << to_text(named_types(writers_text)) << ", in the code "
          << to_text(s.writers);
    }
    EXPECT_EQ(named_types(readers_text), s.readers)
        << "readers in the docs " << to_text(named_types(readers_text)) << ", in the code "
        << to_text(s.readers);
  }
  for (const auto& kv : from_code) {
    EXPECT_TRUE(documented.count(kv.first)) << kv.first << " is in the code but not in TOPICS.md";
  }
}

// A component type and the folder of its README.
const std::map<std::string, std::string>& readme_dirs() {
  static const std::map<std::string, std::string> dirs{
      {"console", "console"}, {"ndi_adapter", "ndi_adapter"},
      {"planner", "planner"}, {"registration", "registration"},
      {"roi", "roi"},         {"safety_monitor", "safety_monitor"},
      {"sampler", "sampler"}, {"ur5_adapter", "ur5_adapter"},
      {"volume", "volume"}};
  return dirs;
}

TEST(DocsMatchCode, EveryComponentReadmeListsItsPortsAndParametersAsTheCodeDeclaresThem) {
  std::set<std::string> with_readme;
  for (const auto& [type, dir] : readme_dirs()) {
    with_readme.insert(type);
    const auto path = std::string(LAMINA_SOURCE_DIR) + "/components/" + dir + "/README.md";
    SCOPED_TRACE(path);
    const auto text = read_file(path);
    bool found = false;
    std::set<PortRow> documented;
    for (const auto& r :
         table_rows(text, "Ports", "| direction | topic | type | profile | rate |", found)) {
      ASSERT_EQ(r.size(), 5u);
      documented.insert({r[0], first_backticked(r[1]), first_backticked(r[2]), first_word(r[3])});
    }
    EXPECT_TRUE(found) << "no '| direction | topic | type | profile | rate |' table under a "
                          "'## ...Ports...' heading";
    const auto declared = code_ports(type);
    EXPECT_EQ(documented, declared) << "the README says:\n"
                                    << to_text(documented) << "the code declares:\n"
                                    << to_text(declared);

    std::set<std::string> params_documented;
    for (const auto& r :
         table_rows(text, "Parameters", "| parameter | default | meaning |", found)) {
      ASSERT_EQ(r.size(), 3u);
      params_documented.insert(first_backticked(r[0]));
    }
    EXPECT_TRUE(found) << "no '| parameter | default | meaning |' table under '## Parameters'";
    std::set<std::string> params_declared;
    for (const auto& c : code()["components"]) {
      if (c["type"] == type) {
        for (const auto& n : c["parameters"]) params_declared.insert(n.get<std::string>());
      }
    }
    EXPECT_EQ(params_documented, params_declared)
        << "the README lists " << to_text(params_documented) << ", the code declares "
        << to_text(params_declared);
  }
  // The tools hosted for tests and checks (probe_*, volume_sink) are documented in TOPICS.md
  // and apps/tools; every other type needs a README.
  for (const auto& type : component_types()) {
    if (type.rfind("probe_", 0) == 0 || type == "volume_sink") continue;
    EXPECT_TRUE(with_readme.count(type)) << "component type " << type << " has no README here";
  }
}

}  // namespace

namespace {

// The topic expressions of one kind of rule (allow_rule / deny_rule) and one direction
// (publish / subscribe) of a role's permissions template.
std::vector<std::string> role_topics(const std::string& xml, const std::string& rule,
                                     const std::string& direction) {
  std::vector<std::string> out;
  for (std::size_t r = xml.find("<" + rule + ">"); r != std::string::npos;
       r = xml.find("<" + rule + ">", r + 1)) {
    const auto rule_end = xml.find("</" + rule + ">", r);
    const auto d = xml.find("<" + direction + ">", r);
    if (d == std::string::npos || d > rule_end) continue;
    const auto d_end = xml.find("</" + direction + ">", d);
    const std::regex topic("<topic>([^<]+)</topic>");
    const std::string part = xml.substr(d, d_end - d);
    for (auto it = std::sregex_iterator(part.begin(), part.end(), topic);
         it != std::sregex_iterator(); ++it)
      out.push_back((*it)[1].str());
  }
  return out;
}

bool matches_any(const std::vector<std::string>& patterns, const std::string& topic) {
  for (const auto& p : patterns)
    if (::fnmatch(p.c_str(), topic.c_str(), 0) == 0) return true;
  return false;
}

}  // namespace

// Under DDS Security a component runs as the role of its type (security/roles/<type>.xml): every
// topic it writes or reads must be granted there, or the secure deployment fails to create that
// endpoint (a reader added to the code and not to its role once broke the secure runs).
TEST(DocsMatchCode, EverySecurityRoleGrantsThePortsItsComponentDeclares) {
  int roles = 0;
  for (const auto& type : component_types()) {
    const std::string path = std::string(LAMINA_SOURCE_DIR) + "/security/roles/" + type + ".xml";
    std::ifstream f(path);
    if (!f) continue;
    ++roles;
    std::stringstream buffer;
    buffer << f.rdbuf();
    const std::string xml = buffer.str();
    for (const auto& port : code_ports(type)) {
      // The one port a role withholds on purpose: the console draws slices from the raw volume,
      // and a secure console runs with console.slices=false (its README), as its role denies it.
      if (type == "console" && port.topic == "lamina/volume/chunks") continue;
      const std::string direction = port.direction == "out" ? "publish" : "subscribe";
      EXPECT_TRUE(matches_any(role_topics(xml, "allow_rule", direction), port.topic) &&
                  !matches_any(role_topics(xml, "deny_rule", direction), port.topic))
          << "security/roles/" << type << ".xml does not let " << type << " " << direction << " '"
          << port.topic << "' (its port: " << port.direction << " " << port.type << ")";
    }
  }
  EXPECT_GE(roles, 9) << "fewer roles than component types with one";
}
