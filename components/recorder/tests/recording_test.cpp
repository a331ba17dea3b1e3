// The recording file alone: round trip, refusal to overwrite, a file that is not a recording,
// a writer killed mid-run (only committed samples, all of them), a truncated file (read up to
// the last intact sample, with a warning).
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "lamina/recorder/recording.hpp"

using namespace lamina::recorder;

namespace {

std::string fresh_path(const std::string& name) {
  const auto dir =
      std::filesystem::temp_directory_path() / ("lamina-recording-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  const auto p = dir / name;
  std::filesystem::remove(p);
  std::filesystem::remove(p.string() + "-wal");
  std::filesystem::remove(p.string() + "-shm");
  return p.string();
}

RecordedSample sample(const std::string& topic, std::uint64_t i, std::size_t bytes = 64) {
  RecordedSample s;
  s.topic = topic;
  s.writer_guid = "01.0f.00.00|0.0.1.3";
  s.writer_sequence = i;
  s.source_timestamp_ns = 1000000000LL + static_cast<std::int64_t>(i) * 2000000;
  s.reception_realtime_ns = s.source_timestamp_ns + 50000;
  s.reception_monotonic_ns = 5000000000LL + static_cast<std::int64_t>(i) * 2000000;
  s.cdr.resize(bytes);
  for (std::size_t k = 0; k < bytes; ++k) s.cdr[k] = static_cast<std::uint8_t>((i * 31 + k) & 0xff);
  return s;
}

}  // namespace

TEST(Recording, RoundTripKeepsEveryFieldAndTheArrivalOrder) {
  const auto path = fresh_path("roundtrip.db");
  {
    RecordingWriter w(path);
    w.add_topic({"lamina/robot/state", "lamina::RobotState", false, false, false});
    w.add_topic({"lamina/safety/stop", "lamina::StopCommand", true, true, true});
    for (std::uint64_t i = 1; i <= 500; ++i)
      w.add(sample(i % 5 == 0 ? "lamina/safety/stop" : "lamina/robot/state", i));
    w.set_meta("domain_id", "7");
  }
  RecordingReader r(path);
  ASSERT_EQ(r.topics().size(), 2u);
  EXPECT_TRUE(r.topic("lamina/safety/stop")->exclusive_ownership);
  EXPECT_TRUE(r.topic("lamina/safety/stop")->transient_local);
  EXPECT_FALSE(r.topic("lamina/robot/state")->reliable);
  EXPECT_EQ(r.meta("domain_id"), std::optional<std::string>("7"));
  std::uint64_t expect = 1;
  const auto n = r.for_each({}, [&](const RecordedSample& s) {
    const auto want = sample(expect % 5 == 0 ? "lamina/safety/stop" : "lamina/robot/state", expect);
    EXPECT_EQ(s.topic, want.topic);
    EXPECT_EQ(s.writer_sequence, want.writer_sequence);
    EXPECT_EQ(s.source_timestamp_ns, want.source_timestamp_ns);
    EXPECT_EQ(s.reception_realtime_ns, want.reception_realtime_ns);
    EXPECT_EQ(s.reception_monotonic_ns, want.reception_monotonic_ns);
    EXPECT_EQ(s.cdr, want.cdr);
    ++expect;
    return true;
  });
  EXPECT_EQ(n, 500u);
  EXPECT_EQ(r.for_each({"lamina/safety/stop"}, [](const RecordedSample&) { return true; }), 100u);
  EXPECT_EQ(r.count({"lamina/safety/stop"}), 100u);
  EXPECT_EQ(r.count({}), 500u);
  EXPECT_TRUE(r.warning().empty());
}

TEST(Recording, RefusesToOverwriteAndRejectsWhatIsNotARecording) {
  const auto path = fresh_path("exists.db");
  { RecordingWriter w(path); }
  EXPECT_THROW(RecordingWriter w2(path), RecordingError);
  const auto text = fresh_path("not-a-recording.db");
  std::ofstream(text) << "this is not sqlite\n";
  try {
    RecordingReader r(text);
    FAIL() << "a text file was read as a recording";
  } catch (const RecordingError& e) {
    EXPECT_NE(std::string(e.what()).find("not-a-recording.db"), std::string::npos) << e.what();
  }
  EXPECT_THROW(RecordingReader r(fresh_path("absent.db")), RecordingError);
  RecordingWriter other(fresh_path("other.db"));
  EXPECT_THROW(other.add(sample("lamina/unknown", 1)), RecordingError);
}

TEST(Recording, AWriterKilledMidRunKeepsEverythingCommitted) {
  const auto path = fresh_path("killed.db");
  int pipefd[2];
  ASSERT_EQ(::pipe(pipefd), 0);
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    ::close(pipefd[0]);
    RecordingWriter w(path, 100);
    w.add_topic({"lamina/robot/state", "lamina::RobotState", false, false, false});
    for (std::uint64_t i = 1; i <= 300; ++i) w.add(sample("lamina/robot/state", i));
    w.commit();
    const std::uint64_t committed = 300;
    if (::write(pipefd[1], &committed, sizeof committed) != sizeof committed) ::_exit(3);
    for (std::uint64_t i = 301; i <= 310; ++i)
      w.add(sample("lamina/robot/state", i));  // not committed (within 100 ms)
    ::_exit(0);                                // as kill -9: no destructor, no commit
  }
  ::close(pipefd[1]);
  std::uint64_t committed = 0;
  ASSERT_EQ(::read(pipefd[0], &committed, sizeof committed),
            static_cast<ssize_t>(sizeof committed));
  ::close(pipefd[0]);
  int status = 0;
  ::waitpid(child, &status, 0);
  RecordingReader r(path);
  const auto n = r.for_each({}, [](const RecordedSample&) { return true; });
  EXPECT_GE(n, committed);
  EXPECT_LE(n, 310u);
}

TEST(Recording, ATruncatedFileIsReadUpToItsLastIntactSampleWithAWarning) {
  const auto path = fresh_path("truncated.db");
  {
    RecordingWriter w(path);
    w.add_topic({"lamina/robot/state", "lamina::RobotState", false, false, false});
    for (std::uint64_t i = 1; i <= 4000; ++i) w.add(sample("lamina/robot/state", i, 400));
  }
  // Fold the log into the file, then cut the file to 60 %.
  { RecordingReader r(path); }
  std::filesystem::remove(path + "-wal");
  const auto size = std::filesystem::file_size(path);
  ASSERT_GT(size, 1000000u);
  std::filesystem::resize_file(path, size * 6 / 10);
  RecordingReader r(path);
  std::uint64_t last = 0;
  bool in_order = true;
  const auto n = r.for_each({}, [&](const RecordedSample& s) {
    if (in_order &&
        !(s.writer_sequence == last + 1 && s.cdr == sample(s.topic, s.writer_sequence, 400).cdr)) {
      ADD_FAILURE() << "after sample " << last << ": sample " << s.writer_sequence << " with "
                    << s.cdr.size() << " bytes";
      in_order = false;
    }
    last = s.writer_sequence;
    return true;
  });
  EXPECT_TRUE(in_order) << "a damaged sample was returned";
  EXPECT_GT(n, 1000u);
  EXPECT_LT(n, 4000u);
  EXPECT_NE(r.warning().find("damaged"), std::string::npos) << r.warning();
}
