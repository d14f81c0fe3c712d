// The SQLite job store: schema and migration, jobs and their paging, idempotency (also under
// concurrency), status rules, checkpoints, chunked series streamed back exactly, and that
// unknown or hostile ids are harmless. Every database is a temporary file.
#include "job_store.h"
#include "temp_database.h"

#include <gtest/gtest.h>

#include "store_lock.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <memory>
#include <set>
#include <string>
#include <thread>
#include <unistd.h>
#include <vector>

namespace sandpile {
namespace {

using test::TempDatabase;

// text has the shape of pattern, where 'd' is a decimal digit and 'h' a lowercase hex one.
bool shaped(const std::string& text, const std::string& pattern) {
  if (text.size() != pattern.size()) return false;
  for (std::size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    const bool digit = c >= '0' && c <= '9';
    if (pattern[i] == 'd' ? !digit
        : pattern[i] == 'h' ? !(digit || (c >= 'a' && c <= 'f'))
                            : c != pattern[i])
      return false;
  }
  return true;
}

// Column c, row r: distinct, exactly representable only as doubles (not small integers).
double value(int c, std::size_t r) { return (c + 1) * 1000.0 + static_cast<double>(r) / 3.0 - 1e-7 * r; }

Series makeSeries(std::size_t rows) {
  Series s;
  s.addColumn("t", "sqrt(d/g)");
  s.addColumn("x_top", "d");
  s.addColumn("K", "m g d");
  for (int c = 0; c < 3; ++c)
    for (std::size_t r = 0; r < rows; ++r) s.columns()[c].values.push_back(value(c, r));
  return s;
}

JobRecord runningJob(JobStore& store, const std::string& spec = "{}") {
  JobRecord job = store.createJob(spec, "");
  EXPECT_TRUE(store.setStatus(job.id, JobStatus::Running, "started"));
  return job;
}

TEST(JobStore, StatusNamesRoundTrip) {
  for (JobStatus s : {JobStatus::Accepted, JobStatus::Running, JobStatus::Successful,
                      JobStatus::Failed, JobStatus::Dismissed})
    EXPECT_EQ(parseJobStatus(toString(s)), s);
  EXPECT_EQ(std::string(toString(JobStatus::Successful)), "successful");
  EXPECT_FALSE(parseJobStatus("Running"));
  EXPECT_FALSE(parseJobStatus(""));
}

TEST(JobStore, UtcNowIsRfc3339WithMilliseconds) {
  const std::string now = utcNow();
  EXPECT_TRUE(shaped(now, "dddd-dd-ddTdd:dd:dd.dddZ")) << now;
}

TEST(JobStore, CreatesSchemaAndReopeningKeepsData) {
  TempDatabase db;
  std::string id;
  {
    JobStore store(db.path());
    EXPECT_EQ(store.schemaVersion(), 4);
    EXPECT_EQ(store.schemaVersion(), JobStore::kSchemaVersion);
    id = store.createJob(R"({"a":1})", "key").id;
    store.saveCheckpoint(id, 7, {1, 2, 3});
  }
  JobStore store(db.path());
  EXPECT_EQ(store.schemaVersion(), 4);
  const auto job = store.job(id);
  ASSERT_TRUE(job);
  EXPECT_EQ(job->spec_json, R"({"a":1})");
  EXPECT_EQ(store.checkpoint(id), (std::vector<std::uint8_t>{1, 2, 3}));
  bool created = true;
  EXPECT_EQ(store.createJob("{}", "key", &created).id, id);
  EXPECT_FALSE(created);
}

TEST(JobStore, MigratesAnEmptyFile) {
  TempDatabase db;
  std::ofstream(db.path()).close();  // version 0: an existing, empty file
  ASSERT_EQ(std::filesystem::file_size(db.path()), 0u);
  JobStore store(db.path());
  EXPECT_EQ(store.schemaVersion(), 4);
  EXPECT_EQ(store.jobs(std::nullopt, 10, 0).size(), 0u);
  EXPECT_EQ(store.createJob("{}", "").seq, 1);
}

// A store's file with its user_version (the big-endian 32-bit integer at offset 60 of the
// database header) set to `version`.
void writeUserVersion(const std::string& path, std::int32_t version) {
  { JobStore store(path); }  // closed: the WAL is checkpointed into the file
  std::fstream file(path, std::ios::in | std::ios::out | std::ios::binary);
  file.seekp(60);
  const auto bits = static_cast<std::uint32_t>(version);
  const char bytes[4] = {static_cast<char>(bits >> 24), static_cast<char>(bits >> 16), static_cast<char>(bits >> 8),
                         static_cast<char>(bits)};
  file.write(bytes, 4);
}

TEST(JobStore, RefusesANewerSchema) {
  TempDatabase db;
  writeUserVersion(db.path(), 5);
  try {
    JobStore store(db.path());
    FAIL() << "opened a database of a newer schema";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("schema version 5"), std::string::npos) << e.what();
  }
}

// A hostile file's negative user_version is refused, not taken for a version before the first.
TEST(JobStore, RefusesANegativeSchemaVersion) {
  TempDatabase db;
  writeUserVersion(db.path(), -1);
  try {
    JobStore store(db.path());
    FAIL() << "opened a database of schema version -1";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("schema version -1, not a version of this store"), std::string::npos) << e.what();
  }
}

// tests/data/store-v1.db was written by the server of schema version 1 (before sweeps): one
// successful job with its series. Opening it migrates to the current version and loses nothing.
TEST(JobStore, MigratesAVersion1DatabaseKeepingItsJobs) {
  TempDatabase db;
  std::filesystem::copy_file(SANDPILE_SOURCE_DIR "/tests/data/store-v1.db", db.path());
  JobStore store(db.path());
  EXPECT_EQ(store.schemaVersion(), 4);
  const auto jobs = store.jobs(std::nullopt, 10, 0);
  ASSERT_EQ(jobs.size(), 1u);
  const JobRecord& job = jobs[0];
  EXPECT_EQ(job.id, "030968836361ad5732d4c10044e697db");
  EXPECT_EQ(job.status, JobStatus::Successful);
  EXPECT_EQ(job.sweep_id, "");
  EXPECT_EQ(job.sweep_point, -1);
  EXPECT_EQ(job.executor, "local");
  EXPECT_TRUE(store.results(job.id));
  std::size_t rows = 0;
  store.readSeries(job.id, {"t"}, [&](std::size_t, const auto& block) { rows += block[0].size(); });
  EXPECT_EQ(rows, 10u);  // duration 5, a sample every 0.5
  // and new sweeps live beside it
  const SweepRecord sweep = store.createSweep("{}", "{}", "local", {{"{}", 0, 0}}, "");
  EXPECT_EQ(store.sweepJobs(sweep.id).size(), 1u);
  EXPECT_EQ(store.jobs(std::nullopt, 10, 0).size(), 2u);
}

// tests/data/store-v2.db (made by tests/data/store-v2.sql from the version-2 schema): a
// successful job with its series, a running job with an old-format checkpoint, an accepted
// job. Opening it migrates to version 3 (job_attempts) and 4 (k_lr_counts "all" in the specs)
// and keeps every job as it was.
TEST(JobStore, MigratesAVersion2DatabaseKeepingItsJobs) {
  TempDatabase db;
  std::filesystem::copy_file(SANDPILE_SOURCE_DIR "/tests/data/store-v2.db", db.path());
  JobStore store(db.path());
  EXPECT_EQ(store.schemaVersion(), 4);
  const auto jobs = store.jobs(std::nullopt, 10, 0);
  ASSERT_EQ(jobs.size(), 3u);
  EXPECT_EQ(jobs[0].status, JobStatus::Successful);
  EXPECT_EQ(jobs[1].status, JobStatus::Running);
  EXPECT_EQ(jobs[2].status, JobStatus::Accepted);
  for (const JobRecord& job : jobs) EXPECT_EQ(job.attempts, 0) << job.id;
  EXPECT_EQ(store.results(jobs[0].id), R"({"state_hash":"0000000000000001"})");
  EXPECT_EQ(jobs[0].spec_json, R"({"observables":{"k_lr_counts":"all"},"run":{"duration":5}})");
  const Series series = store.series(jobs[0].id);
  ASSERT_EQ(series.rows(), 10u);
  EXPECT_EQ(series.columns()[0].values[9], 5.0);
  const auto old = store.checkpoint(jobs[1].id);
  ASSERT_TRUE(old);
  EXPECT_EQ(old->size(), 16u);
  EXPECT_EQ(store.statusHistory(jobs[1].id).size(), 2u);
  // and the new table works beside them
  EXPECT_EQ(store.beginAttempt(jobs[1].id), 1);
  EXPECT_EQ(store.job(jobs[1].id)->attempts, 1);
}

// Schema 4: every job and sweep stored before it had k_l, k_r of all mobile particles, and its
// spec now says "all" (the new default is "table"): the text is the old canonical JSON with that
// one member added, nothing else changes, and a spec that names k_lr_counts or is not a spec
// object is left alone.
TEST(JobStore, Version4WritesTheOldKlrCountsIntoStoredSpecs) {
  const std::string before = R"({"observables":{"count":true,"k_lr":true},"run":{"seed":18446744073709551615,"dt":0.001}})";
  EXPECT_EQ(withStoredKlrCounts(before),
            R"({"observables":{"count":true,"k_lr":true,"k_lr_counts":"all"},"run":{"dt":0.001,"seed":18446744073709551615}})");
  EXPECT_EQ(withStoredKlrCounts("{}"), R"({"observables":{"k_lr_counts":"all"}})");
  for (const char* kept : {R"({"observables":{"k_lr_counts":"pile"}})", "[1,2]", "not json", R"({"observables":3})"})
    EXPECT_EQ(withStoredKlrCounts(kept), kept);

  TempDatabase db;
  std::string job, sweep, child;
  const std::string old = R"({"observables":{"k_lr":true},"scene":{"table_width":20.0}})";
  {
    JobStore store(db.path());
    job = store.createJob(old, "").id;
    const SweepRecord s = store.createSweep(R"({"base":)" + old + R"(,"grid":[],"replicas":1})", "{}", "local",
                                            {{old, 0, 0}}, "");
    sweep = s.id;
    child = store.sweepJobs(s.id).at(0).id;
  }
  {  // back to version 3, as a server of that schema left it
    std::fstream file(db.path(), std::ios::in | std::ios::out | std::ios::binary);
    file.seekp(60);
    const char three[4] = {0, 0, 0, 3};
    file.write(three, 4);
  }
  JobStore store(db.path());
  EXPECT_EQ(store.schemaVersion(), 4);
  const std::string migrated = R"({"observables":{"k_lr":true,"k_lr_counts":"all"},"scene":{"table_width":20.0}})";
  EXPECT_EQ(store.job(job)->spec_json, migrated);
  EXPECT_EQ(store.job(child)->spec_json, migrated);
  EXPECT_EQ(store.sweep(sweep)->request_json, R"({"base":)" + migrated + R"(,"grid":[],"replicas":1})");
  // A job stored by this version keeps what it says.
  const std::string fresh = R"({"observables":{"k_lr_counts":"pile"}})";
  const std::string id = store.createJob(fresh, "").id;
  EXPECT_EQ(store.job(id)->spec_json, fresh);
}

// Checkpoints carry state only; the series rows are stored beside them as the run goes, in
// the same transaction, and finishJob appends the rest: the series read back is exactly the
// whole one, and nothing of the checkpoint is left once the job is final.
TEST(JobStore, CheckpointsStoreTheSeriesAsTheRunGoes) {
  TempDatabase db;
  JobStore store(db.path());
  const JobRecord job = runningJob(store);
  const Series whole = makeSeries(20000);
  auto prefix = [&](std::size_t rows) {
    Series s = whole;
    for (auto& c : s.columns()) c.values.resize(rows);
    return s;
  };
  ASSERT_TRUE(store.saveCheckpoint(job.id, 10, {1}, prefix(0)));
  EXPECT_EQ(store.series(job.id).rows(), 0u);
  EXPECT_EQ(store.series(job.id).columns().size(), 3u);
  ASSERT_TRUE(store.saveCheckpoint(job.id, 20, {2}, prefix(5000)));
  ASSERT_TRUE(store.saveCheckpoint(job.id, 30, {3}, prefix(9000)));  // across a chunk boundary
  ASSERT_TRUE(store.saveCheckpoint(job.id, 40, {4}, prefix(9000)));  // nothing new
  EXPECT_EQ(store.checkpoint(job.id), (std::vector<std::uint8_t>{4}));
  const Series mid = store.series(job.id);
  ASSERT_EQ(mid.rows(), 9000u);
  for (int c = 0; c < 3; ++c)
    EXPECT_EQ(std::memcmp(mid.columns()[c].values.data(), whole.columns()[c].values.data(), 9000 * 8), 0);
  EXPECT_THROW(store.saveCheckpoint(job.id, 50, {5}, prefix(100)), StoreError);  // shorter than stored
  Series renamed = prefix(9500);
  renamed.columns()[1].name = "y_top";
  EXPECT_THROW(store.saveCheckpoint(job.id, 50, {5}, renamed), StoreError);

  JobOutputs outputs;
  outputs.series = whole;
  outputs.results_json = "{}";
  ASSERT_TRUE(store.finishJob(job.id, outputs, "finished"));
  EXPECT_FALSE(store.checkpoint(job.id)) << "a final job keeps no checkpoint";
  const Series done = store.series(job.id);
  ASSERT_EQ(done.rows(), 20000u);
  for (int c = 0; c < 3; ++c)
    EXPECT_EQ(std::memcmp(done.columns()[c].values.data(), whole.columns()[c].values.data(), 20000 * 8), 0);
  std::size_t streamed = 0;
  store.readSeries(job.id, {"t"}, [&](std::size_t first, const auto& block) {
    EXPECT_EQ(first, streamed);
    for (std::size_t r = 0; r < block[0].size(); ++r) EXPECT_EQ(block[0][r], value(0, first + r));
    streamed += block[0].size();
  });
  EXPECT_EQ(streamed, 20000u);
  EXPECT_FALSE(store.saveCheckpoint(job.id, 60, {6}, whole)) << "only a running job checkpoints";
}

TEST(JobStore, FailedOrDismissedJobsKeepNoCheckpointNorPartialSeries) {
  TempDatabase db;
  JobStore store(db.path());
  for (JobStatus end : {JobStatus::Failed, JobStatus::Dismissed}) {
    const JobRecord job = runningJob(store);
    ASSERT_TRUE(store.saveCheckpoint(job.id, 10, {1, 2}, makeSeries(100)));
    ASSERT_TRUE(store.setStatus(job.id, end, "end"));
    EXPECT_FALSE(store.checkpoint(job.id));
    EXPECT_EQ(store.series(job.id).columns().size(), 0u);
  }
  const JobRecord job = runningJob(store);
  ASSERT_TRUE(store.saveCheckpoint(job.id, 10, {1, 2}, makeSeries(100)));
  store.discardProgress(job.id);
  EXPECT_FALSE(store.checkpoint(job.id));
  EXPECT_EQ(store.series(job.id).rows(), 0u);
}

TEST(JobStore, AttemptsAreNumberedAndAbandonedOnesCounted) {
  TempDatabase db;
  JobStore store(db.path());
  const JobRecord job = runningJob(store);
  EXPECT_EQ(store.beginAttempt(job.id), 1);
  store.endAttempt(job.id, 1, "suspended");
  EXPECT_EQ(store.abandonAttempts(job.id), 0);  // a shutdown in order is not a process end
  EXPECT_EQ(store.beginAttempt(job.id), 2);     // then the process dies during attempt 2
  EXPECT_EQ(store.abandonAttempts(job.id), 1);
  EXPECT_EQ(store.abandonAttempts(job.id), 1);  // counted once
  EXPECT_EQ(store.beginAttempt(job.id), 3);
  EXPECT_EQ(store.abandonAttempts(job.id), 2);
  const auto attempts = store.attempts(job.id);
  ASSERT_EQ(attempts.size(), 3u);
  EXPECT_EQ(attempts[0].outcome, "suspended");
  EXPECT_FALSE(attempts[0].ended.empty());
  EXPECT_EQ(attempts[1].outcome, "process_ended");
  EXPECT_EQ(attempts[2].outcome, "process_ended");
  EXPECT_EQ(store.job(job.id)->attempts, 3);
}

// A second connection holding the write lock makes a write wait out the busy timeout and
// throw a StoreError marked transient (the runner retries those); other errors are not.
TEST(JobStore, BusyDatabaseThrowsATransientError) {
  TempDatabase db;
  JobStore store(db.path(), StoreOptions{50});
  const JobRecord job = store.createJob("{}", "");
  {
    test::WriteLock lock(db.path());
    try {
      store.setStatus(job.id, JobStatus::Running, "blocked");
      FAIL() << "wrote past another connection's write lock";
    } catch (const StoreError& e) {
      EXPECT_TRUE(e.transient) << e.what();
    }
  }
  EXPECT_TRUE(store.setStatus(job.id, JobStatus::Running, "free again"));
  const int attempt = store.beginAttempt(job.id);
  try {
    store.endAttempt(job.id, attempt, "exploded");  // a CHECK constraint: not transient
    FAIL();
  } catch (const StoreError& e) {
    EXPECT_FALSE(e.transient) << e.what();
  }
}

TEST(JobStore, SweepAndItsChildrenAreStoredTogether) {
  TempDatabase db;
  JobStore store(db.path());
  const std::string single = store.createJob("{}", "").id;
  bool created = false;
  const SweepRecord sweep = store.createSweep(R"({"replicas":2})", R"({"cpu_hours":1})", "external",
                                              {{"{\"a\":0}", 0, 0}, {"{\"a\":1}", 0, 1}, {"{\"a\":2}", 1, 0}},
                                              "sweep-key", &created);
  EXPECT_TRUE(created);
  EXPECT_EQ(sweep.request_json, R"({"replicas":2})");
  EXPECT_EQ(sweep.estimate_json, R"({"cpu_hours":1})");
  EXPECT_EQ(sweep.executor, "external");
  EXPECT_EQ(sweep.dismissed, "");
  const auto children = store.sweepJobs(sweep.id);
  ASSERT_EQ(children.size(), 3u);
  for (std::size_t i = 0; i < children.size(); ++i) {
    EXPECT_EQ(children[i].sweep_id, sweep.id);
    EXPECT_EQ(children[i].status, JobStatus::Accepted);
    EXPECT_EQ(children[i].executor, "external");
    EXPECT_EQ(children[i].spec_json, "{\"a\":" + std::to_string(i) + "}");
  }
  EXPECT_EQ(children[1].sweep_point, 0);
  EXPECT_EQ(children[1].sweep_replica, 1);
  EXPECT_EQ(children[2].sweep_point, 1);
  EXPECT_EQ(store.jobs(std::nullopt, 10, 0, sweep.id).size(), 3u);
  EXPECT_EQ(store.jobs(std::nullopt, 10, 0).size(), 4u);
  EXPECT_EQ(store.job(single)->sweep_id, "");

  // The same key gives the same sweep and adds nothing.
  EXPECT_EQ(store.createSweep("{}", "{}", "local", {{"{}", 0, 0}}, "sweep-key", &created).id, sweep.id);
  EXPECT_FALSE(created);
  EXPECT_EQ(store.jobs(std::nullopt, 10, 0).size(), 4u);
  EXPECT_EQ(store.sweeps(10, 0).size(), 1u);

  EXPECT_TRUE(store.markSweepDismissed(sweep.id));
  EXPECT_FALSE(store.markSweepDismissed(sweep.id));
  EXPECT_NE(store.sweep(sweep.id)->dismissed, "");
  EXPECT_FALSE(store.sweep("nope"));
}

TEST(JobStore, CreateJobRoundTripsEveryField) {
  TempDatabase db;
  JobStore store(db.path());
  bool created = false;
  const JobRecord made = store.createJob(R"({"scene":"quick"})", "client-key-1", &created);
  EXPECT_TRUE(created);
  EXPECT_TRUE(shaped(made.id, std::string(32, 'h'))) << made.id;
  EXPECT_EQ(made.seq, 1);
  EXPECT_EQ(made.status, JobStatus::Accepted);
  EXPECT_EQ(made.spec_json, R"({"scene":"quick"})");
  EXPECT_EQ(made.idempotency_key, "client-key-1");
  EXPECT_EQ(made.created.size(), 24u);
  EXPECT_EQ(made.updated, made.created);
  EXPECT_EQ(made.started, "");
  EXPECT_EQ(made.finished, "");
  EXPECT_EQ(made.message, "");
  EXPECT_EQ(made.progress, 0);
  EXPECT_EQ(made.eta_seconds, -1);

  ASSERT_TRUE(store.setStatus(made.id, JobStatus::Running, "running now"));
  store.setProgress(made.id, 42.5, 12.25, 1234.5, 99.75);
  const auto job = store.job(made.id);
  ASSERT_TRUE(job);
  EXPECT_EQ(job->id, made.id);
  EXPECT_EQ(job->seq, 1);
  EXPECT_EQ(job->status, JobStatus::Running);
  EXPECT_EQ(job->spec_json, made.spec_json);
  EXPECT_EQ(job->idempotency_key, "client-key-1");
  EXPECT_EQ(job->created, made.created);
  EXPECT_EQ(job->started.size(), 24u);
  EXPECT_EQ(job->finished, "");
  EXPECT_GE(job->updated, made.created);
  EXPECT_EQ(job->message, "running now");
  EXPECT_EQ(job->progress, 42.5);
  EXPECT_EQ(job->sim_time, 12.25);
  EXPECT_EQ(job->steps_per_second, 1234.5);
  EXPECT_EQ(job->eta_seconds, 99.75);

  // Without a key: a new job each time, with an empty key; ids are unique.
  const JobRecord a = store.createJob("{}", "", &created);
  EXPECT_TRUE(created);
  const JobRecord b = store.createJob("{}", "");
  EXPECT_EQ(a.idempotency_key, "");
  EXPECT_NE(a.id, b.id);
  EXPECT_EQ(a.seq, 2);
  EXPECT_EQ(b.seq, 3);
}

TEST(JobStore, IdempotencyKeyReturnsTheSameJob) {
  TempDatabase db;
  JobStore store(db.path());
  bool created = false;
  const JobRecord first = store.createJob(R"({"n":1})", "k", &created);
  EXPECT_TRUE(created);
  const JobRecord again = store.createJob(R"({"n":2})", "k", &created);
  EXPECT_FALSE(created);
  EXPECT_EQ(again.id, first.id);
  EXPECT_EQ(again.spec_json, R"({"n":1})");  // the first spec stays
  EXPECT_NE(store.createJob("{}", "other").id, first.id);
  EXPECT_EQ(store.jobs(std::nullopt, 100, 0).size(), 2u);
  EXPECT_EQ(store.statusHistory(first.id).size(), 1u);
}

TEST(JobStore, IdempotencyKeyFromEightThreadsMakesOneJob) {
  TempDatabase db;
  JobStore shared(db.path());
  // Eight threads on the one store, and eight on stores of their own (separate connections,
  // so the write lock and the busy timeout do the work, not the store's mutex).
  for (bool ownConnection : {false, true}) {
    const std::string key = ownConnection ? "own" : "shared";
    std::vector<std::string> ids(8);
    std::vector<int> createdCount(8, 0);
    std::vector<std::string> errors(8);
    std::vector<std::thread> threads;
    for (int t = 0; t < 8; ++t)
      threads.emplace_back([&, t] {
        try {
          std::unique_ptr<JobStore> own;
          if (ownConnection) own = std::make_unique<JobStore>(db.path());
          JobStore& store = ownConnection ? *own : shared;
          bool created = false;
          ids[t] = store.createJob("{}", key, &created).id;
          createdCount[t] = created ? 1 : 0;
        } catch (const std::exception& e) {
          errors[t] = e.what();
        }
      });
    for (auto& thread : threads) thread.join();
    for (const auto& e : errors) EXPECT_EQ(e, "");
    EXPECT_EQ(std::set<std::string>(ids.begin(), ids.end()).size(), 1u) << key;
    EXPECT_EQ(std::count(createdCount.begin(), createdCount.end(), 1), 1) << key;
  }
  EXPECT_EQ(shared.jobs(std::nullopt, 100, 0).size(), 2u);
}

TEST(JobStore, PagesWithAfterSeqAndStatusFilter) {
  TempDatabase db;
  JobStore store(db.path());
  std::vector<JobRecord> made;
  for (int i = 0; i < 7; ++i) made.push_back(store.createJob("{\"i\":" + std::to_string(i) + "}", ""));
  for (int i : {1, 3, 4}) ASSERT_TRUE(store.setStatus(made[i].id, JobStatus::Running, ""));

  std::vector<std::string> seen;
  std::int64_t cursor = 0;
  for (;;) {
    const auto page = store.jobs(std::nullopt, 3, cursor);
    if (page.empty()) break;
    EXPECT_LE(page.size(), 3u);
    for (const auto& j : page) {
      EXPECT_GT(j.seq, cursor);
      seen.push_back(j.id);
      cursor = j.seq;
    }
  }
  ASSERT_EQ(seen.size(), 7u);
  for (int i = 0; i < 7; ++i) EXPECT_EQ(seen[i], made[i].id);

  const auto running = store.jobs(JobStatus::Running, 2, 0);
  ASSERT_EQ(running.size(), 2u);
  EXPECT_EQ(running[0].id, made[1].id);
  EXPECT_EQ(running[1].id, made[3].id);
  const auto rest = store.jobs(JobStatus::Running, 2, running[1].seq);
  ASSERT_EQ(rest.size(), 1u);
  EXPECT_EQ(rest[0].id, made[4].id);
  EXPECT_TRUE(store.jobs(JobStatus::Failed, 10, 0).empty());
  EXPECT_TRUE(store.jobs(std::nullopt, 0, 0).empty());

  EXPECT_EQ(store.idsWithStatus(JobStatus::Running),
            (std::vector<std::string>{made[1].id, made[3].id, made[4].id}));
  EXPECT_EQ(store.idsWithStatus(JobStatus::Accepted),
            (std::vector<std::string>{made[0].id, made[2].id, made[5].id, made[6].id}));
}

TEST(JobStore, StatusTransitionsAndHistory) {
  TempDatabase db;
  JobStore store(db.path());
  const JobRecord job = store.createJob("{}", "");
  EXPECT_FALSE(store.setStatus(job.id, JobStatus::Successful, ""));  // not from accepted
  EXPECT_FALSE(store.setStatus(job.id, JobStatus::Accepted, ""));
  ASSERT_TRUE(store.setStatus(job.id, JobStatus::Running, "first run"));
  const std::string started = store.job(job.id)->started;
  EXPECT_FALSE(started.empty());
  EXPECT_FALSE(store.setStatus(job.id, JobStatus::Accepted, ""));   // no way back
  std::this_thread::sleep_for(std::chrono::milliseconds(5));
  ASSERT_TRUE(store.setStatus(job.id, JobStatus::Running, "resumed after restart"));
  EXPECT_EQ(store.job(job.id)->started, started);  // kept
  EXPECT_EQ(store.job(job.id)->message, "resumed after restart");
  ASSERT_TRUE(store.setStatus(job.id, JobStatus::Failed, "out of particles"));
  const auto failed = store.job(job.id);
  EXPECT_EQ(failed->status, JobStatus::Failed);
  EXPECT_FALSE(failed->finished.empty());
  EXPECT_EQ(failed->message, "out of particles");

  // A final state never changes, whatever comes next.
  for (JobStatus next : {JobStatus::Accepted, JobStatus::Running, JobStatus::Successful,
                         JobStatus::Failed, JobStatus::Dismissed})
    EXPECT_FALSE(store.setStatus(job.id, next, "late")) << toString(next);
  store.setProgress(job.id, 50, 1, 1, 1);  // ignored
  const auto after = store.job(job.id);
  EXPECT_EQ(after->status, JobStatus::Failed);
  EXPECT_EQ(after->message, "out of particles");
  EXPECT_EQ(after->updated, failed->updated);
  EXPECT_EQ(after->progress, failed->progress);

  const auto history = store.statusHistory(job.id);
  ASSERT_EQ(history.size(), 4u);
  EXPECT_EQ(history[0].first, JobStatus::Accepted);
  EXPECT_EQ(history[1].first, JobStatus::Running);
  EXPECT_EQ(history[2].first, JobStatus::Running);
  EXPECT_EQ(history[3].first, JobStatus::Failed);
  for (std::size_t i = 1; i < history.size(); ++i) EXPECT_GE(history[i].second, history[i - 1].second);

  // accepted -> dismissed, and running -> successful / dismissed.
  const JobRecord a = store.createJob("{}", "");
  EXPECT_TRUE(store.setStatus(a.id, JobStatus::Dismissed, "by user"));
  EXPECT_FALSE(store.job(a.id)->finished.empty());
  EXPECT_EQ(store.job(a.id)->started, "");
  EXPECT_FALSE(store.setStatus(a.id, JobStatus::Running, ""));
  const JobRecord b = runningJob(store);
  EXPECT_TRUE(store.setStatus(b.id, JobStatus::Successful, "done"));
  EXPECT_EQ(store.job(b.id)->progress, 100);
  const JobRecord c = runningJob(store);
  EXPECT_TRUE(store.setStatus(c.id, JobStatus::Dismissed, ""));
}

TEST(JobStore, CheckpointReplacesAndReadsBackExactly) {
  TempDatabase db;
  JobStore store(db.path());
  const JobRecord job = runningJob(store);
  EXPECT_FALSE(store.checkpoint(job.id));
  std::vector<std::uint8_t> first(1000);
  for (std::size_t i = 0; i < first.size(); ++i) first[i] = static_cast<std::uint8_t>(i * 7);
  store.saveCheckpoint(job.id, 100, first);
  EXPECT_EQ(store.checkpoint(job.id), first);
  std::vector<std::uint8_t> second(300000);
  for (std::size_t i = 0; i < second.size(); ++i) second[i] = static_cast<std::uint8_t>(255 - i % 251);
  second[0] = 0;  // bytes, not text: zeros inside
  second[1000] = 0;
  store.saveCheckpoint(job.id, 200, second);
  EXPECT_EQ(store.checkpoint(job.id), second);
  store.saveCheckpoint(job.id, 300, {});
  const auto empty = store.checkpoint(job.id);
  ASSERT_TRUE(empty);
  EXPECT_TRUE(empty->empty());
}

TEST(JobStore, FinishJobStoresChunkedSeriesReadBackExactly) {
  TempDatabase db;
  JobStore store(db.path());
  const JobRecord job = runningJob(store);
  constexpr std::size_t kRows = 20000;  // more than two chunks of 8192
  JobOutputs outputs;
  outputs.series = makeSeries(kRows);
  outputs.series.columns()[1].values[5] = -0.0;  // bits, not just values, survive
  outputs.results_json = R"({"alpha":-1.5})";
  outputs.spectrum_csv = "f,S\n1,2\n";
  outputs.spectrum_json = R"({"f":[1]})";
  ASSERT_TRUE(store.finishJob(job.id, outputs, "finished"));

  const auto done = store.job(job.id);
  EXPECT_EQ(done->status, JobStatus::Successful);
  EXPECT_EQ(done->progress, 100);
  EXPECT_FALSE(done->finished.empty());
  EXPECT_EQ(done->message, "finished");
  EXPECT_EQ(store.statusHistory(job.id).back().first, JobStatus::Successful);
  EXPECT_EQ(store.results(job.id), outputs.results_json);
  EXPECT_EQ(store.spectrumCsv(job.id), outputs.spectrum_csv);
  EXPECT_EQ(store.spectrumJson(job.id), outputs.spectrum_json);
  EXPECT_EQ(store.seriesColumns(job.id),
            (std::vector<std::pair<std::string, std::string>>{
                {"t", "sqrt(d/g)"}, {"x_top", "d"}, {"K", "m g d"}}));

  // A subset, in another order than stored.
  const std::vector<std::string> wanted = {"K", "t"};
  const std::vector<int> source = {2, 0};
  std::vector<std::vector<double>> got(2);
  std::vector<std::size_t> blockRows;
  std::size_t expectedFirst = 0;
  const std::size_t rows = store.readSeries(
      job.id, wanted, [&](std::size_t first, const std::vector<std::vector<double>>& block) {
        EXPECT_EQ(first, expectedFirst);
        ASSERT_EQ(block.size(), 2u);
        EXPECT_EQ(block[0].size(), block[1].size());
        for (int c = 0; c < 2; ++c) got[c].insert(got[c].end(), block[c].begin(), block[c].end());
        blockRows.push_back(block[0].size());
        expectedFirst += block[0].size();
      });
  EXPECT_EQ(rows, kRows);
  EXPECT_GE(blockRows.size(), 3u);  // several blocks
  for (std::size_t n : blockRows) EXPECT_LE(n, 8192u);
  for (int c = 0; c < 2; ++c) {
    ASSERT_EQ(got[c].size(), kRows);
    const auto& stored = outputs.series.columns()[source[c]].values;
    EXPECT_EQ(std::memcmp(got[c].data(), stored.data(), kRows * sizeof(double)), 0) << wanted[c];
  }

  // The bits of -0.0 and of a column asked for twice.
  std::vector<double> x;
  store.readSeries(job.id, {"x_top", "x_top"},
                   [&](std::size_t, const std::vector<std::vector<double>>& block) {
                     EXPECT_EQ(block[0], block[1]);
                     x.insert(x.end(), block[0].begin(), block[0].end());
                   });
  ASSERT_EQ(x.size(), kRows);
  EXPECT_TRUE(std::signbit(x[5]));
  EXPECT_EQ(x[6], value(1, 6));

  // A finished job is final: no second finish.
  EXPECT_FALSE(store.finishJob(job.id, outputs, "again"));
}

TEST(JobStore, ReadSeriesNamesAnUnknownColumn) {
  TempDatabase db;
  JobStore store(db.path());
  const JobRecord job = runningJob(store);
  JobOutputs outputs;
  outputs.series = makeSeries(10);
  ASSERT_TRUE(store.finishJob(job.id, outputs, ""));
  int calls = 0;
  try {
    store.readSeries(job.id, {"t", "no_such_column"},
                     [&](std::size_t, const std::vector<std::vector<double>>&) { ++calls; });
    FAIL() << "no exception for an unknown column";
  } catch (const StoreError& e) {
    EXPECT_NE(std::string(e.what()).find("no_such_column"), std::string::npos) << e.what();
  }
  EXPECT_EQ(calls, 0);
  // Outputs that were not given are absent.
  EXPECT_FALSE(store.results(job.id));
  EXPECT_FALSE(store.spectrumCsv(job.id));
  EXPECT_FALSE(store.spectrumJson(job.id));
}

TEST(JobStore, FinishJobOnADismissedJobStoresNothing) {
  TempDatabase db;
  JobStore store(db.path());
  const JobRecord job = runningJob(store);
  ASSERT_TRUE(store.setStatus(job.id, JobStatus::Dismissed, "by user"));
  JobOutputs outputs;
  outputs.series = makeSeries(100);
  outputs.results_json = "{}";
  outputs.spectrum_csv = "f\n";
  EXPECT_FALSE(store.finishJob(job.id, outputs, "done"));
  EXPECT_EQ(store.job(job.id)->status, JobStatus::Dismissed);
  EXPECT_TRUE(store.seriesColumns(job.id).empty());
  EXPECT_FALSE(store.results(job.id));
  EXPECT_FALSE(store.spectrumCsv(job.id));
  EXPECT_THROW(store.readSeries(job.id, {"t"}, [](std::size_t, const std::vector<std::vector<double>>&) {}),
               StoreError);
  // Nor on an accepted one.
  const JobRecord accepted = store.createJob("{}", "");
  EXPECT_FALSE(store.finishJob(accepted.id, outputs, "done"));
  EXPECT_EQ(store.job(accepted.id)->status, JobStatus::Accepted);
  EXPECT_TRUE(store.seriesColumns(accepted.id).empty());
}

TEST(JobStore, CountsByStatus) {
  TempDatabase db;
  JobStore store(db.path());
  auto counts = store.countsByStatus();
  EXPECT_EQ(counts.size(), 5u);
  for (const auto& [status, n] : counts) EXPECT_EQ(n, 0) << toString(status);
  for (int i = 0; i < 3; ++i) store.createJob("{}", "");
  const JobRecord r = runningJob(store);
  const JobRecord s = runningJob(store);
  ASSERT_TRUE(store.setStatus(s.id, JobStatus::Successful, ""));
  const JobRecord d = store.createJob("{}", "");
  ASSERT_TRUE(store.setStatus(d.id, JobStatus::Dismissed, ""));
  counts = store.countsByStatus();
  EXPECT_EQ(counts[JobStatus::Accepted], 3);
  EXPECT_EQ(counts[JobStatus::Running], 1);
  EXPECT_EQ(counts[JobStatus::Successful], 1);
  EXPECT_EQ(counts[JobStatus::Failed], 0);
  EXPECT_EQ(counts[JobStatus::Dismissed], 1);
}

TEST(JobStore, UnknownIdsGiveNothingNotExceptions) {
  TempDatabase db;
  JobStore store(db.path());
  const std::string unknown(32, 'f');
  EXPECT_FALSE(store.job(unknown));
  EXPECT_FALSE(store.setStatus(unknown, JobStatus::Running, ""));
  EXPECT_TRUE(store.statusHistory(unknown).empty());
  EXPECT_NO_THROW(store.setProgress(unknown, 1, 2, 3, 4));
  EXPECT_NO_THROW(store.saveCheckpoint(unknown, 1, {1, 2}));
  EXPECT_FALSE(store.checkpoint(unknown));
  EXPECT_FALSE(store.finishJob(unknown, JobOutputs{}, ""));
  EXPECT_FALSE(store.results(unknown));
  EXPECT_FALSE(store.spectrumCsv(unknown));
  EXPECT_FALSE(store.spectrumJson(unknown));
  EXPECT_TRUE(store.seriesColumns(unknown).empty());
  EXPECT_EQ(store.readSeries(unknown, {"t"}, [](std::size_t, const std::vector<std::vector<double>>&) {
    ADD_FAILURE() << "called for an unknown job";
  }), 0u);
  EXPECT_TRUE(store.jobs(std::nullopt, 10, 0).empty());
}

TEST(JobStore, HostileTextIsOnlyData) {
  TempDatabase db;
  JobStore store(db.path());
  const JobRecord job = store.createJob("{}", "");
  const std::string hostile = "x'; DROP TABLE jobs; --";
  EXPECT_FALSE(store.job(hostile));
  EXPECT_FALSE(store.setStatus(hostile, JobStatus::Dismissed, hostile));
  store.setProgress(hostile, 1, 1, 1, 1);
  store.saveCheckpoint(hostile, 1, {1});
  EXPECT_FALSE(store.results(hostile));
  // As a key and a spec it is stored verbatim.
  const JobRecord odd = store.createJob(hostile, hostile);
  EXPECT_EQ(store.job(odd.id)->spec_json, hostile);
  EXPECT_EQ(store.createJob("{}", hostile).id, odd.id);
  ASSERT_TRUE(store.job(job.id));  // the table is still there
  EXPECT_EQ(store.jobs(std::nullopt, 10, 0).size(), 2u);
}

TEST(JobStore, MissingFolderThrowsAClearError) {
  const std::string path = ::testing::TempDir() + "job_store_test_no_such_folder/sub/jobs.db";
  try {
    JobStore store(path);
    FAIL() << "opened " << path;
  } catch (const StoreError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("cannot open database"), std::string::npos) << what;
    EXPECT_NE(what.find(path), std::string::npos) << what;
    EXPECT_NE(what.find("folder"), std::string::npos) << what;
  }
}

}  // namespace
}  // namespace sandpile
