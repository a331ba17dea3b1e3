// A recording: every sample of every recorded topic, as the writer's CDR bytes with the
// metadata DDS gave the reader, in one SQLite file. No DDS here (the glue is dds_recorder /
// dds_replay); unit-tested alone.
//
// Why SQLite: one file, transactions (a commit every 100 ms bounds what a kill -9 loses),
// WAL journaling (a crash never corrupts what was committed), and a file anyone can open with
// the sqlite3 shell. Payloads stay CDR: replay republishes exactly the bytes that were seen.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "lamina/core/errors.hpp"

struct sqlite3;
struct sqlite3_stmt;

namespace lamina::recorder {

// What a topic was announced with: enough to make a matching writer on replay.
struct TopicInfo {
  std::string name;       // e.g. "lamina/robot/state"
  std::string type_name;  // e.g. "lamina::RobotState"
  bool reliable = false;
  bool transient_local = false;
  bool exclusive_ownership = false;
};

struct RecordedSample {
  std::string topic;
  std::string writer_guid;
  std::uint64_t writer_sequence = 0;       // RTPS sequence number of the sample at its writer
  std::int64_t source_timestamp_ns = 0;    // the writer's clock (CLOCK_REALTIME)
  std::int64_t reception_realtime_ns = 0;  // the recorder's CLOCK_REALTIME on arrival
  std::int64_t reception_monotonic_ns =
      0;                          // the recorder's CLOCK_MONOTONIC on arrival (replay timing)
  std::vector<std::uint8_t> cdr;  // the serialized payload, encapsulation header included
};

// A recording file that cannot be made, opened or read (bad input, exit 2).
class RecordingError : public core::Error {
 public:
  using core::Error::Error;
};

// Appends samples; commits at most `commit_period_ms` after a sample was added (call
// `add` from one thread, or guard it). Creates the file; refuses to overwrite an existing one.
class RecordingWriter {
 public:
  RecordingWriter(const std::string& path, int commit_period_ms = 100);
  ~RecordingWriter();  // commits what is left
  RecordingWriter(const RecordingWriter&) = delete;
  RecordingWriter& operator=(const RecordingWriter&) = delete;

  void set_meta(const std::string& key, const std::string& value);
  // Idempotent per topic name.
  void add_topic(const TopicInfo& topic);
  void add(const RecordedSample& sample);
  // Commits if the period has passed since the last commit (cheap; call it periodically).
  void maybe_commit(std::int64_t now_monotonic_ns);
  void commit();
  std::uint64_t samples_written() const { return samples_; }
  const std::string& path() const { return path_; }

 private:
  void exec(const char* sql);
  void begin();
  std::string path_;
  sqlite3* db_ = nullptr;
  sqlite3_stmt* insert_sample_ = nullptr;
  sqlite3_stmt* insert_topic_ = nullptr;
  std::vector<std::string> topics_;  // index + 1 = topic id
  std::int64_t commit_period_ns_;
  std::int64_t last_commit_ns_ = 0;
  bool in_transaction_ = false;
  std::uint64_t samples_ = 0;
};

// Reads a recording in arrival order. A damaged or truncated file is read up to its last
// intact sample; `warning()` then says where and why it stopped.
class RecordingReader {
 public:
  explicit RecordingReader(const std::string& path);  // throws RecordingError: not a recording
  ~RecordingReader();
  RecordingReader(const RecordingReader&) = delete;
  RecordingReader& operator=(const RecordingReader&) = delete;

  const std::vector<TopicInfo>& topics() const { return topics_; }
  const TopicInfo* topic(const std::string& name) const;
  std::optional<std::string> meta(const std::string& key) const;
  // Calls `visit` for every sample (of `topic_filter`'s topics, all when empty) in arrival
  // order; `visit` returns false to stop. Returns the number visited.
  std::uint64_t for_each(const std::vector<std::string>& topic_filter,
                         const std::function<bool(const RecordedSample&)>& visit);
  // How many samples (of `topic_filter`'s topics, all when empty) the file holds, without
  // reading them (for progress; a damaged file may yield fewer).
  std::uint64_t count(const std::vector<std::string>& topic_filter) const;
  const std::string& warning() const { return warning_; }

 private:
  sqlite3* db_ = nullptr;
  std::string path_;
  std::vector<TopicInfo> topics_;
  std::vector<std::pair<std::string, std::string>> meta_;
  std::string warning_;
};

}  // namespace lamina::recorder
