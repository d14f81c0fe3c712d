// The job runner in-process, over a real store on a temporary file: its failure path under a
// store that throws (busy past every retry, or busy for a while), a damaged checkpoint that
// restarts the job from the start with a warning, the count of runs that ended the process,
// the cap check before running, and DELETE in the pile build freeing the worker.
#include "job_runner.h"
#include "temp_database.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <chrono>
#include <filesystem>
#include <string>
#include <thread>
#include <unistd.h>

#include "job_results.h"
#include "jobspec.h"
#include "sandpile/checkpoint.h"
#include "sandpile/initial_pile.h"
#include "sandpile/job_pipeline.h"
#include "store_lock.h"
#include "test_support.h"

namespace sandpile {
namespace {

using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;

using test::TempDatabase;

// A small job that runs in well under a second.
const char* kSmallSpec =
    R"({"scene": {"table_width": 8, "feed": {"interval": 0.5}, "pile": {"settle_time": 2}},
        "run": {"duration": 3, "transient": 0, "sample_interval": 0.05, "seed": 5}})";

// The deadline only bounds a hang (a job of kSmallSpec runs in well under a second).
std::optional<JobRecord> waitFor(JobStore& store, const std::string& id, JobStatus status,
                                 std::chrono::milliseconds timeout = 120s) {
  const auto deadline = Clock::now() + timeout;
  while (Clock::now() < deadline) {
    auto job = store.job(id);
    if (job && job->status == status) return job;
    std::this_thread::sleep_for(5ms);
  }
  return store.job(id);
}

RunnerOptions quietOptions() {
  RunnerOptions o;
  o.workers = 1;
  o.pile_cache = "";  // every build from scratch
  return o;
}

// fail() under a store whose write lock another connection holds past every retry: the
// error is logged, nothing escapes the worker (no std::terminate), the worker is free again
// and takes the next job once the store is back.
TEST(JobRunner, FailWithAStoreThatThrowsNeverEndsTheProcess) {
  TempDatabase db;
  JobStore store(db.path(), StoreOptions{20});
  const JobRecord bad = store.createJob("this is not a job spec", "");
  const JobRecord good = store.createJob(kSmallSpec, "");
  RunnerOptions options = quietOptions();
  options.store_retry_seconds = 0.3;
  JobRunner runner(store, options);
  {
    test::CapturedStderr log;
    test::WriteLock lock(db.path());
    runner.enqueue(bad.id);
    // Past the runner's 0.3 s of retries it logs the failure it could not record; then its
    // worker is free.
    const std::string line = "job " + bad.id + " could not be marked failed";
    ASSERT_TRUE(test::waitUntil([&] { return log.text().find(line) != std::string::npos; }, 60s,
                                "the log line \"" + line + "\""));
    EXPECT_TRUE(test::waitUntil([&] { return runner.busyWorkers() == 0; }, 60s, "the worker to be free"));
  }
  EXPECT_EQ(store.job(bad.id)->status, JobStatus::Accepted) << "the store could not record it";
  runner.enqueue(good.id);
  EXPECT_EQ(waitFor(store, good.id, JobStatus::Successful)->status, JobStatus::Successful);
}

// The same failure with the lock released within the retries: the job is failed as it should.
TEST(JobRunner, FailRetriesABusyStoreWithBackoff) {
  TempDatabase db;
  JobStore store(db.path(), StoreOptions{20});
  const JobRecord bad = store.createJob("this is not a job spec", "");
  RunnerOptions options = quietOptions();
  options.store_retry_seconds = 10;
  JobRunner runner(store, options);
  {
    test::WriteLock lock(db.path());
    runner.enqueue(bad.id);
    // The worker takes the job (its first write, setting it failed, follows at once and finds
    // the store busy); the store stays busy a further 0.5 s, well within the 10 s of retries.
    ASSERT_TRUE(test::waitUntil([&] { return runner.queued() == 0 && runner.busyWorkers() == 1; }, 60s,
                                "the worker to take the job"));
    std::this_thread::sleep_for(500ms);  // the fault's duration, not a wait for an event
  }
  const auto failed = waitFor(store, bad.id, JobStatus::Failed);
  ASSERT_EQ(failed->status, JobStatus::Failed);
  EXPECT_NE(failed->message.find("stored spec no longer valid"), std::string::npos) << failed->message;
}

// A job left running with a damaged checkpoint restarts from the start, says so in its status
// message, and ends with the bits of an uninterrupted run.
TEST(JobRunner, ADamagedCheckpointRestartsTheJobWithAWarning) {
  TempDatabase db;
  JobStore store(db.path());
  const JobConfig config = parseJobSpec(kSmallSpec).config;
  const JobRun reference = runJob(config, JobHooks{});
  ASSERT_EQ(reference.outcome, JobRun::Outcome::Finished);

  const JobRecord job = store.createJob(kSmallSpec, "");
  ASSERT_TRUE(store.setStatus(job.id, JobStatus::Running, "running"));
  {
    Simulation sim(config, buildInitialPile(config));
    sim.run(1000);
    std::vector<std::uint8_t> bytes = sealCheckpoint(sim);
    bytes[bytes.size() / 2] ^= 0x10;
    ASSERT_TRUE(store.saveCheckpoint(job.id, sim.stepCount(), bytes, sim.series()));
  }
  JobRunner runner(store, quietOptions());
  runner.resumeFromStore();
  const auto done = waitFor(store, job.id, JobStatus::Successful);
  ASSERT_EQ(done->status, JobStatus::Successful) << done->message;
  EXPECT_NE(done->message.find("warning: restarted from the start: checkpoint checksum mismatch"),
            std::string::npos) << done->message;
  const auto results = nlohmann::json::parse(*store.results(job.id));
  EXPECT_EQ(results.value("state_hash", ""), hexHash(reference.simulation->stateHash()));
  EXPECT_EQ(store.series(job.id).rows(), reference.simulation->series().rows());
}

// The measured rate (the sweep estimates' particle-steps per second) leaves out sleeping jobs:
// the cost model counts their resting grains awake, so their rate is many times the awake one.
TEST(JobRunner, TheMeasuredRateLeavesOutSleepingJobs) {
  TempDatabase db;
  JobStore store(db.path());
  RunnerOptions options = quietOptions();
  options.min_rate_seconds = 0;  // the small jobs count
  JobRunner runner(store, options);
  nlohmann::json sleepy = nlohmann::json::parse(kSmallSpec);
  sleepy["scene"]["effects"]["sleeping"] = true;
  const JobRecord asleep = store.createJob(sleepy.dump(), "");
  runner.enqueue(asleep.id);
  ASSERT_EQ(waitFor(store, asleep.id, JobStatus::Successful)->status, JobStatus::Successful);
  int jobs = -1;
  EXPECT_EQ(runner.measuredRate(&jobs), 0.0);
  EXPECT_EQ(jobs, 0);
  const JobRecord awake = store.createJob(kSmallSpec, "");
  runner.enqueue(awake.id);
  ASSERT_EQ(waitFor(store, awake.id, JobStatus::Successful)->status, JobStatus::Successful);
  EXPECT_GT(runner.measuredRate(&jobs), 0.0);
  EXPECT_EQ(jobs, 1);
}

// A version-2 database's running job has a checkpoint of the old format: after the migration
// it restarts with a warning instead of failing or crashing.
TEST(JobRunner, AnOldFormatCheckpointFromAMigratedStoreRestartsTheJob) {
  TempDatabase db;
  std::filesystem::copy_file(SANDPILE_SOURCE_DIR "/tests/data/store-v2.db", db.path());
  JobStore store(db.path());
  JobRunner runner(store, quietOptions());
  runner.resumeFromStore();
  const std::string id = "5ac0c0ffee5ac0c0ffee5ac0c0ffee02";
  const auto done = waitFor(store, id, JobStatus::Successful);
  ASSERT_EQ(done->status, JobStatus::Successful) << done->message;
  EXPECT_NE(done->message.find("warning: restarted from the start: checkpoint"), std::string::npos)
      << done->message;
}

// Attempts left open are runs that ended the process; with max_process_ends of them the job
// is failed at start, saying so, and never run.
TEST(JobRunner, AJobThatEndedTheProcessTooOftenIsFailedAtStart) {
  TempDatabase db;
  JobStore store(db.path());
  const JobRecord job = store.createJob(kSmallSpec, "");
  ASSERT_TRUE(store.setStatus(job.id, JobStatus::Running, "running"));
  store.beginAttempt(job.id);
  store.abandonAttempts(job.id);  // the first process ended
  store.beginAttempt(job.id);     // and so does the second, unseen yet
  RunnerOptions options = quietOptions();
  options.max_process_ends = 2;
  JobRunner runner(store, options);
  runner.resumeFromStore();
  const auto failed = store.job(job.id);
  ASSERT_EQ(failed->status, JobStatus::Failed);
  EXPECT_NE(failed->message.find("ended the process 2 times"), std::string::npos) << failed->message;
  EXPECT_EQ(store.attempts(job.id).size(), 2u) << "it was not run again";
}

TEST(JobRunner, CapProblemRefusesAJobBeforeItRuns) {
  TempDatabase db;
  JobStore store(db.path());
  const JobRecord job = store.createJob(kSmallSpec, "");
  RunnerOptions options = quietOptions();
  options.caps.max_particle_steps = 1000;
  JobRunner runner(store, options);
  EXPECT_TRUE(runner.capProblem(parseJobSpec(kSmallSpec).config));
  runner.enqueue(job.id);
  const auto failed = waitFor(store, job.id, JobStatus::Failed);
  ASSERT_EQ(failed->status, JobStatus::Failed);
  EXPECT_NE(failed->message.find("refused before running"), std::string::npos) << failed->message;
  EXPECT_EQ(store.attempts(job.id).size(), 0u);
}

// dismiss() in the middle of a long pile build (a 3D cone of table width 40 settles for many
// seconds): the worker is free within a second, and the attempt says "dismissed".
TEST(JobRunner, DismissDuringThePileBuildFreesTheWorkerWithinASecond) {
  TempDatabase db;
  JobStore store(db.path());
  const JobRecord job = store.createJob(R"({"scene": {"dimension": 3, "table_width": 40}, "run": {"duration": 1}})", "");
  JobRunner runner(store, quietOptions());
  runner.enqueue(job.id);
  ASSERT_EQ(waitFor(store, job.id, JobStatus::Running)->status, JobStatus::Running);
  // In the middle of the build: the worker has computed a CPU-second in it (work done, not
  // wall time, which a loaded machine stretches), and the store still has no progress.
  const double cpu = test::processCpuSeconds(getpid());
  ASSERT_TRUE(test::waitUntil([&] { return test::processCpuSeconds(getpid()) > cpu + 1; }, 120s,
                              "a CPU-second of the pile build"));
  ASSERT_EQ(runner.busyWorkers(), 1);
  ASSERT_EQ(store.job(job.id)->progress, 0) << "still in the pile build";
  const auto t0 = Clock::now();
  ASSERT_TRUE(runner.dismiss(job.id));
  ASSERT_TRUE(test::waitUntil([&] { return runner.busyWorkers() == 0; }, 60s, "the worker to be free", 1ms));
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  // The bound is the promise (a dismissed job's worker is free within a second,
  // docs/reliability.md); it takes milliseconds, so a loaded machine keeps it.
  EXPECT_LT(seconds, 1.0);
  std::printf("dismissed in the pile build: worker free after %.3f s\n", seconds);
  const auto attempts = store.attempts(job.id);
  ASSERT_EQ(attempts.size(), 1u);
  EXPECT_EQ(attempts[0].outcome, "dismissed");
}

}  // namespace
}  // namespace sandpile
