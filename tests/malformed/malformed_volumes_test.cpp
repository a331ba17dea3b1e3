// The malformed-volume corpus (tests/malformed/volumes/, written by
// scripts/lib/make_malformed_volumes.py; cases.json says what each file is and what its error
// must say): `lamina info FILE` on each must exit 2 with one `error: 'PATH': ...` line holding
// the expected words, within 60 s, under a 4 GiB address-space limit (prlimit), so a header that
// makes the reader allocate gigabytes fails here instead of passing slowly.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "process.hpp"

namespace {

struct Case {
  std::string path, expect, why;
};
// gtest names each case by name_of; this keeps its listing from dumping the struct's bytes.
void PrintTo(const Case& c, std::ostream* os) { *os << c.path; }

std::vector<Case> cases() {
  std::ifstream f(std::string(LAMINA_SOURCE_DIR) + "/tests/malformed/cases.json");
  const auto j = nlohmann::json::parse(f);
  std::vector<Case> out;
  for (const auto& c : j.at("cases")) out.push_back({c.at("path"), c.at("expect"), c.at("why")});
  return out;
}

class MalformedVolume : public ::testing::TestWithParam<Case> {};

TEST_P(MalformedVolume, ClearErrorAndExitCode2) {
  const Case& c = GetParam();
  const std::string file = std::string(LAMINA_SOURCE_DIR) + "/tests/malformed/volumes/" + c.path;
  ASSERT_TRUE(std::filesystem::exists(file)) << file;
  const std::string log = lamina::testing::temp_dir("malformed") + "/info.log";
  lamina::testing::ChildProcess p(
      {"/usr/bin/prlimit", "--as=4294967296", "--", LAMINA_EXE, "info", file}, log);
  const auto code = p.wait(std::chrono::seconds(60));
  ASSERT_TRUE(code.has_value()) << c.path << " (" << c.why << "): still running after 60 s";
  const std::string out = lamina::testing::read_file(log);
  EXPECT_EQ(*code, 2) << c.path << " (" << c.why << "):\n" << out;
  EXPECT_NE(out.find("error: '" + file), std::string::npos) << "the error names the file:\n" << out;
  EXPECT_NE(out.find(c.expect), std::string::npos)
      << c.path << " (" << c.why << "): expected '" << c.expect << "' in:\n"
      << out;
}

std::string name_of(const ::testing::TestParamInfo<Case>& info) {
  std::string n;
  for (char ch : info.param.path)
    n.push_back(std::isalnum(static_cast<unsigned char>(ch)) ? ch : '_');
  return n;
}

INSTANTIATE_TEST_SUITE_P(Corpus, MalformedVolume, ::testing::ValuesIn(cases()), name_of);

TEST(MalformedCorpus, CoversEveryFormatAndTheIssuesKinds) {
  std::string all;
  for (const auto& c : cases()) all += c.path + " " + c.why + "\n";
  for (const char* needle :
       {"nifti_", "nrrd_", "mha_", "dicom_", "truncated", "NaN", "2-D", "declared"}) {
    EXPECT_NE(all.find(needle), std::string::npos) << needle;
  }
}

}  // namespace
