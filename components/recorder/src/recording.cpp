#include "lamina/recorder/recording.hpp"

#include <sqlite3.h>
#include <time.h>

#include <filesystem>

namespace lamina::recorder {

namespace {

constexpr int kFormatVersion = 1;

std::int64_t now_monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000 + ts.tv_nsec;
}

std::string sqlite_error(sqlite3* db, const std::string& what) {
  return what + ": " + (db ? sqlite3_errmsg(db) : "out of memory");
}

}  // namespace

// --------------------------------------------------------------------------------- writer
RecordingWriter::RecordingWriter(const std::string& path, int commit_period_ms)
    : path_(path), commit_period_ns_(static_cast<std::int64_t>(commit_period_ms) * 1000000) {
  if (std::filesystem::exists(path))
    throw RecordingError("recording '" + path + "' exists already (not overwritten)");
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE | SQLITE_OPEN_CREATE, nullptr) !=
      SQLITE_OK) {
    const std::string e = sqlite_error(db_, "cannot create recording '" + path + "'");
    sqlite3_close(db_);
    db_ = nullptr;
    throw RecordingError(e);
  }
  // WAL: a commit is one append to the log, and a crash (kill -9) keeps every committed
  // transaction. synchronous=NORMAL: no fsync per commit (that would cost milliseconds); the
  // data is in the kernel at each commit, so only a power cut could lose the last ones.
  exec("PRAGMA journal_mode=WAL");
  exec("PRAGMA synchronous=NORMAL");
  exec("CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT NOT NULL)");
  exec(
      "CREATE TABLE topics (id INTEGER PRIMARY KEY, name TEXT UNIQUE NOT NULL, type TEXT NOT NULL, "
      "reliable INTEGER NOT NULL, "
      "transient_local INTEGER NOT NULL, exclusive_ownership INTEGER NOT NULL)");
  exec(
      "CREATE TABLE samples (id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL, writer_guid TEXT "
      "NOT NULL, "
      "writer_sequence INTEGER NOT NULL, source_ns INTEGER NOT NULL, reception_realtime_ns INTEGER "
      "NOT NULL, "
      "reception_monotonic_ns INTEGER NOT NULL, cdr BLOB NOT NULL)");
  if (sqlite3_prepare_v2(db_,
                         "INSERT INTO samples (topic_id, writer_guid, writer_sequence, source_ns, "
                         "reception_realtime_ns, "
                         "reception_monotonic_ns, cdr) VALUES (?, ?, ?, ?, ?, ?, ?)",
                         -1, &insert_sample_, nullptr) != SQLITE_OK ||
      sqlite3_prepare_v2(db_,
                         "INSERT INTO topics (id, name, type, reliable, transient_local, "
                         "exclusive_ownership) VALUES (?, ?, ?, ?, ?, ?)",
                         -1, &insert_topic_, nullptr) != SQLITE_OK) {
    throw RecordingError(sqlite_error(db_, "recording '" + path + "'"));
  }
  set_meta("format", "lamina-recording");
  set_meta("format_version", std::to_string(kFormatVersion));
  commit();
}

RecordingWriter::~RecordingWriter() {
  try {
    commit();
  } catch (...) {}
  sqlite3_finalize(insert_sample_);
  sqlite3_finalize(insert_topic_);
  sqlite3_close(db_);
}

void RecordingWriter::exec(const char* sql) {
  char* err = nullptr;
  if (sqlite3_exec(db_, sql, nullptr, nullptr, &err) != SQLITE_OK) {
    const std::string e =
        std::string("recording '") + path_ + "': " + (err ? err : "?") + " (" + sql + ")";
    sqlite3_free(err);
    throw RecordingError(e);
  }
}

void RecordingWriter::begin() {
  if (in_transaction_) return;
  exec("BEGIN");
  in_transaction_ = true;
}

void RecordingWriter::set_meta(const std::string& key, const std::string& value) {
  begin();
  sqlite3_stmt* st = nullptr;
  sqlite3_prepare_v2(db_, "INSERT OR REPLACE INTO meta (key, value) VALUES (?, ?)", -1, &st,
                     nullptr);
  sqlite3_bind_text(st, 1, key.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(st, 2, value.c_str(), -1, SQLITE_TRANSIENT);
  const int rc = sqlite3_step(st);
  sqlite3_finalize(st);
  if (rc != SQLITE_DONE) throw RecordingError(sqlite_error(db_, "recording '" + path_ + "': meta"));
}

void RecordingWriter::add_topic(const TopicInfo& t) {
  for (const auto& n : topics_) {
    if (n == t.name) return;
  }
  begin();
  topics_.push_back(t.name);
  sqlite3_reset(insert_topic_);
  sqlite3_bind_int64(insert_topic_, 1, static_cast<sqlite3_int64>(topics_.size()));
  sqlite3_bind_text(insert_topic_, 2, t.name.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_text(insert_topic_, 3, t.type_name.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_int(insert_topic_, 4, t.reliable ? 1 : 0);
  sqlite3_bind_int(insert_topic_, 5, t.transient_local ? 1 : 0);
  sqlite3_bind_int(insert_topic_, 6, t.exclusive_ownership ? 1 : 0);
  if (sqlite3_step(insert_topic_) != SQLITE_DONE)
    throw RecordingError(sqlite_error(db_, "recording '" + path_ + "': topic " + t.name));
}

void RecordingWriter::add(const RecordedSample& s) {
  std::size_t id = 0;
  for (std::size_t i = 0; i < topics_.size(); ++i) {
    if (topics_[i] == s.topic) id = i + 1;
  }
  if (id == 0)
    throw RecordingError("recording '" + path_ + "': sample of unknown topic '" + s.topic +
                         "' (add_topic first)");
  begin();
  sqlite3_reset(insert_sample_);
  sqlite3_bind_int64(insert_sample_, 1, static_cast<sqlite3_int64>(id));
  sqlite3_bind_text(insert_sample_, 2, s.writer_guid.c_str(), -1, SQLITE_TRANSIENT);
  sqlite3_bind_int64(insert_sample_, 3, static_cast<sqlite3_int64>(s.writer_sequence));
  sqlite3_bind_int64(insert_sample_, 4, s.source_timestamp_ns);
  sqlite3_bind_int64(insert_sample_, 5, s.reception_realtime_ns);
  sqlite3_bind_int64(insert_sample_, 6, s.reception_monotonic_ns);
  sqlite3_bind_blob(insert_sample_, 7, s.cdr.data(), static_cast<int>(s.cdr.size()), SQLITE_STATIC);
  if (sqlite3_step(insert_sample_) != SQLITE_DONE)
    throw RecordingError(sqlite_error(db_, "recording '" + path_ + "': sample"));
  ++samples_;
  maybe_commit(now_monotonic_ns());
}

void RecordingWriter::maybe_commit(std::int64_t now_ns) {
  if (in_transaction_ && now_ns - last_commit_ns_ >= commit_period_ns_) commit();
}

void RecordingWriter::commit() {
  last_commit_ns_ = now_monotonic_ns();
  if (!in_transaction_) return;
  in_transaction_ = false;
  exec("COMMIT");
}

// --------------------------------------------------------------------------------- reader
RecordingReader::RecordingReader(const std::string& path) : path_(path) {
  if (!std::filesystem::exists(path))
    throw RecordingError("recording '" + path + "' does not exist");
  // Read-write so that SQLite can replay a crashed writer's WAL into view; nothing is written.
  if (sqlite3_open_v2(path.c_str(), &db_, SQLITE_OPEN_READWRITE, nullptr) != SQLITE_OK) {
    const std::string e = sqlite_error(db_, "cannot open recording '" + path + "'");
    sqlite3_close(db_);
    db_ = nullptr;
    throw RecordingError(e);
  }
  // A truncated file holds fewer pages than its header says; SQLite refuses such a file unless
  // writable_schema is on, and then reads every intact page (nothing is written here).
  sqlite3_exec(db_, "PRAGMA writable_schema=ON", nullptr, nullptr, nullptr);
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db_, "SELECT key, value FROM meta", -1, &st, nullptr) != SQLITE_OK) {
    const std::string e = sqlite_error(db_, "'" + path + "' is not a Lamina recording");
    sqlite3_close(db_);
    db_ = nullptr;
    throw RecordingError(e);
  }
  while (sqlite3_step(st) == SQLITE_ROW) {
    meta_.emplace_back(reinterpret_cast<const char*>(sqlite3_column_text(st, 0)),
                       reinterpret_cast<const char*>(sqlite3_column_text(st, 1)));
  }
  sqlite3_finalize(st);
  if (meta("format") != std::optional<std::string>("lamina-recording")) {
    sqlite3_close(db_);
    db_ = nullptr;
    throw RecordingError("'" + path + "' is not a Lamina recording (no format mark)");
  }
  if (sqlite3_prepare_v2(db_,
                         "SELECT name, type, reliable, transient_local, exclusive_ownership FROM "
                         "topics ORDER BY id",
                         -1, &st, nullptr) != SQLITE_OK) {
    const std::string e = sqlite_error(db_, "recording '" + path + "': topics");
    sqlite3_close(db_);
    db_ = nullptr;
    throw RecordingError(e);
  }
  while (sqlite3_step(st) == SQLITE_ROW) {
    TopicInfo t;
    t.name = reinterpret_cast<const char*>(sqlite3_column_text(st, 0));
    t.type_name = reinterpret_cast<const char*>(sqlite3_column_text(st, 1));
    t.reliable = sqlite3_column_int(st, 2) != 0;
    t.transient_local = sqlite3_column_int(st, 3) != 0;
    t.exclusive_ownership = sqlite3_column_int(st, 4) != 0;
    topics_.push_back(t);
  }
  sqlite3_finalize(st);
}

RecordingReader::~RecordingReader() { sqlite3_close(db_); }

const TopicInfo* RecordingReader::topic(const std::string& name) const {
  for (const auto& t : topics_) {
    if (t.name == name) return &t;
  }
  return nullptr;
}

std::optional<std::string> RecordingReader::meta(const std::string& key) const {
  for (const auto& [k, v] : meta_) {
    if (k == key) return v;
  }
  return std::nullopt;
}

std::uint64_t RecordingReader::count(const std::vector<std::string>& filter) const {
  std::string sql = "SELECT COUNT(*) FROM samples s JOIN topics t ON t.id = s.topic_id";
  for (std::size_t i = 0; i < filter.size(); ++i) sql += (i == 0 ? " WHERE t.name IN (?" : ", ?");
  if (!filter.empty()) sql += ")";
  sqlite3_stmt* st = nullptr;
  if (sqlite3_prepare_v2(db_, sql.c_str(), -1, &st, nullptr) != SQLITE_OK) return 0;
  for (std::size_t i = 0; i < filter.size(); ++i)
    sqlite3_bind_text(st, static_cast<int>(i + 1), filter[i].c_str(), -1, SQLITE_TRANSIENT);
  std::uint64_t n = 0;
  if (sqlite3_step(st) == SQLITE_ROW) n = static_cast<std::uint64_t>(sqlite3_column_int64(st, 0));
  sqlite3_finalize(st);
  return n;
}

std::uint64_t RecordingReader::for_each(const std::vector<std::string>& filter,
                                        const std::function<bool(const RecordedSample&)>& visit) {
  sqlite3_stmt* st = nullptr;
  const char* sql =
      "SELECT s.id, t.name, s.writer_guid, s.writer_sequence, s.source_ns, "
      "s.reception_realtime_ns, s.reception_monotonic_ns, s.cdr "
      "FROM samples s JOIN topics t ON t.id = s.topic_id ORDER BY s.id";
  if (sqlite3_prepare_v2(db_, sql, -1, &st, nullptr) != SQLITE_OK) {
    warning_ = sqlite_error(db_, "recording '" + path_ + "': no readable samples");
    return 0;
  }
  std::uint64_t visited = 0;
  std::int64_t last_id = 0;
  RecordedSample s;
  int rc = SQLITE_ROW;
  while ((rc = sqlite3_step(st)) == SQLITE_ROW) {
    const std::int64_t id = sqlite3_column_int64(st, 0);
    // Samples are numbered 1, 2, 3 ... and never deleted: a gap is a lost page (a truncated
    // file reads as zeros there), so what follows it is not the recording any more.
    if (id != last_id + 1) {
      warning_ = "recording '" + path_ + "' is damaged: sample " + std::to_string(last_id + 1) +
                 " is missing; read up to sample " + std::to_string(last_id);
      rc = SQLITE_DONE;
      break;
    }
    last_id = id;
    s.topic = reinterpret_cast<const char*>(sqlite3_column_text(st, 1));
    bool wanted = filter.empty();
    for (const auto& f : filter) wanted = wanted || f == s.topic;
    if (!wanted) continue;
    s.writer_guid = reinterpret_cast<const char*>(sqlite3_column_text(st, 2));
    s.writer_sequence = static_cast<std::uint64_t>(sqlite3_column_int64(st, 3));
    s.source_timestamp_ns = sqlite3_column_int64(st, 4);
    s.reception_realtime_ns = sqlite3_column_int64(st, 5);
    s.reception_monotonic_ns = sqlite3_column_int64(st, 6);
    const auto* blob = static_cast<const std::uint8_t*>(sqlite3_column_blob(st, 7));
    s.cdr.assign(blob, blob + sqlite3_column_bytes(st, 7));
    ++visited;
    if (!visit(s)) break;
  }
  if (rc != SQLITE_ROW && rc != SQLITE_DONE) {
    warning_ = "recording '" + path_ + "' is damaged after sample " + std::to_string(last_id) +
               " (" + sqlite3_errmsg(db_) + "): read up to there";
  }
  sqlite3_finalize(st);
  return visited;
}

}  // namespace lamina::recorder
