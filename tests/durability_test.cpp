// Durability and shutdown against the real sandpile-server (docs/reliability.md "Durability and shutdown"):
// SIGKILL at random moments of one job, twenty times, and the result is the bits of an
// uninterrupted run; DELETE frees the worker within a second in the pile build and in the
// step loop; SIGTERM exits within 5 s after a final checkpoint and the job resumes
// bit-identically; a second signal exits at once; a dismissed queued job never runs after a
// restart; a job whose runs keep ending the process is failed, not resumed for ever.
#include <signal.h>
#include <sys/wait.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <memory>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "http_curl.h"
#include "job_store.h"
#include "server_harness.h"

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;
using sandpile::test::ServerProcess;
using sandpile::test::TempDir;
using namespace sandpile::test;
using namespace sandpile::test::http;

// A small 2D job: a table of 12 disks, a short settle (the pile builds in a fraction of a
// second), 300 time units of feeding sampled every 0.1 (3000 rows), spectrum on.
json smallSpec(double duration = 300, double settle = 10) {
  return {{"scene", {{"table_width", 12}, {"feed", {{"interval", 5}}}, {"pile", {{"settle_time", settle}}}}},
          {"run", {{"duration", duration}, {"transient", 5}, {"sample_interval", 0.1}, {"seed", 3}}},
          {"analysis", {{"spectrum", {{"segment_length", 10}}}, {"fit", {{"f_lo", 0.15}, {"f_hi", 2}}}}}};
}

bool isFinal(const json& d) {
  return hasStatus(d, "successful") || hasStatus(d, "failed") || hasStatus(d, "dismissed");
}

std::string submit(const ServerProcess& server, const fs::path& dir, const json& spec) {
  const HttpResult created = postText(server.url(), dir, spec.dump());
  EXPECT_EQ(created.status, 201) << created.raw;
  return created.document().value("jobID", "");
}

json waitFinal(const ServerProcess& server, const std::string& id, std::chrono::milliseconds timeout = 120s) {
  return pollJob(server.url(), id, isFinal, timeout, 50ms);
}

// The bits of a finished job: its series CSV and its results' state hash.
struct Bits {
  std::string series, state_hash;
};
Bits bitsOf(const ServerProcess& server, const std::string& id) {
  const HttpResult series = get(server.url() + "/jobs/" + id + "/series");
  EXPECT_EQ(series.status, 200) << series.raw.substr(0, 400);
  const json results = get(server.url() + "/jobs/" + id + "/results").document();
  return {series.body, results.value("state_hash", "")};
}

// Seconds from now until sandpile_busy_workers reads 0 (polled), or +inf after a minute (a
// hang).
double secondsUntilIdle(const ServerProcess& server) {
  const auto t0 = Clock::now();
  if (!waitUntil([&] { return busyWorkers(server.url()) == 0; }, 60s, "sandpile_busy_workers 0", 10ms)) return 1e9;
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Waits until the server has used `seconds` more CPU time than now: work done in the stage it
// is in (wall time, which a loaded machine stretches, says little about how far it got).
// The promise (docs/reliability.md): a dismissed job's stage stops within a second, and the
// worker is free. What the promise bounds is the work the job does after the DELETE: under
// 1 CPU-second of the server from just before the DELETE until no worker is busy (the server
// computes nothing else here; the polls cost milliseconds). It takes tens of milliseconds on a
// quiet machine. The wall-clock time adds the machine's scheduling: a loaded 2-core machine
// (four builds beside the suite) once took 1.27 s, so it is bounded at 5 s, a hang bound.
void expectFreedWithinTheStop(const ServerProcess& server, double cpu_before, double idle) {
  const double cpu = processCpuSeconds(server.pid()) - cpu_before;
  EXPECT_LT(cpu, 1.0) << "CPU-seconds from the DELETE to sandpile_busy_workers 0";
  EXPECT_LT(idle, 5.0) << "seconds from the DELETE's answer to sandpile_busy_workers 0";
  std::printf("sandpile_busy_workers 0 %.3f s (%.3f CPU-s) after the DELETE's answer\n", idle, cpu);
}

::testing::AssertionResult cpuSecondsMore(const ServerProcess& server, double seconds) {
  const double start = processCpuSeconds(server.pid());
  return waitUntil([&] { return processCpuSeconds(server.pid()) >= start + seconds; }, 120s,
                   std::to_string(seconds) + " CPU-seconds more of the server");
}

// Twenty SIGKILLs at moments drawn from a seeded generator: three within 0.1 s of a worker
// taking the job (the pile build, which a kill keeps out of the pile cache), thirteen as the store reports the run past progress marks drawn
// in [3, 90] % (the step loop between checkpoints, loading one), one as soon as the store shows the run at 100 %, and three within 2 ms of a
// restart's worker taking the job (its attempt appears in the store), which resumes from the
// run's end straight into the calibration, the analysis and storing the outputs. Where each
// kill landed is read from the store afterwards. Each time the server restarts on the same
// database; the job's series and state hash are those of the same job run uninterrupted.
TEST(Durability, TwentySigkillsAtRandomMomentsThenTheResultIsBitIdentical) {
  // Progress is stored every 20 ms, so that the marks are seen while the run is at them: at
  // the default 0.5 s a fast machine runs the whole job between two reports (it did: 4 of 13
  // kills landed in the step loop, the others after the job had finished).
  const std::vector<std::string> options = {"--checkpoint-interval", "0.2", "--max-process-ends", "100",
                                            "--progress-interval", "0.02"};
  TempDir refDir, killDir;
  // Both servers run at nice 5: the after-run window (calibration, analysis, storing) is a few
  // milliseconds, and a test polling the store every millisecond must not lose the CPU to them.
  constexpr int kNice = 5;
  ServerProcess reference(refDir.path, options, kNice);
  ASSERT_TRUE(reference.started()) << reference.log();
  // A settle of 300 time units: the pile build lasts long enough (0.3 s on a fast machine)
  // for the first kills to land in it.
  const json spec = smallSpec(500, 300);
  const std::string refId = submit(reference, refDir.path, spec);

  auto server = std::make_unique<ServerProcess>(killDir.path, options, kNice);
  ASSERT_TRUE(server->started()) << server->log();
  const std::string id = submit(*server, killDir.path, spec);
  ASSERT_EQ(id.size(), 32u);

  std::mt19937_64 rng(20261216);
  std::uniform_int_distribution<int> start(0, 100), late(0, 2);
  // The step-loop kills land at progress marks, not at wall-clock moments, so that a fast
  // machine cannot finish the run before they are spent (CI did, with 0.6 s sleeps): thirteen
  // marks drawn in [3, 90] % and sorted; each kill waits for the store to report its mark.
  std::uniform_real_distribution<double> mark(3, 90);
  std::vector<double> marks(13);
  for (double& m : marks) m = mark(rng);
  std::sort(marks.begin(), marks.end());
  int kills = 0, inPileOrQueue = 0, stepping = 0, afterRun = 0, afterStoring = 0, attemptsBeforeRestart = 0;
  const std::string db = (killDir.path / "sandpile.db").string();
  // Polls the store itself (a millisecond apart, no HTTP in between) until pred(job).
  auto watch = [&](const std::function<bool(const sandpile::JobRecord&)>& pred) {
    sandpile::JobStore store(db);
    return waitUntil([&] {
      const auto job = store.job(id);
      return job && pred(*job);
    }, 120s, "the store to show the job at kill " + std::to_string(kills + 1) + "'s moment", 1ms);
  };
  for (int k = 0; k < 20; ++k) {
    // (The random delays below are the kills' moments, drawn on purpose; every wait is on the
    // store.)
    if (k < 3) {  // a worker has taken the job (its attempt is stored), then up to 0.1 s
      ASSERT_TRUE(watch([&](const sandpile::JobRecord& j) {
        return j.attempts > attemptsBeforeRestart || sandpile::isFinal(j.status);
      }));
      std::this_thread::sleep_for(std::chrono::milliseconds(start(rng)));
    } else if (k < 16) {  // once the run has passed its mark
      const double at = marks[static_cast<std::size_t>(k - 3)];
      ASSERT_TRUE(watch([at](const sandpile::JobRecord& j) { return j.progress >= at || sandpile::isFinal(j.status); }));
    } else if (k == 16) {  // the run's end: the calibration, the analysis and storing follow
      ASSERT_TRUE(watch([](const sandpile::JobRecord& j) { return j.progress >= 100 || sandpile::isFinal(j.status); }));
    } else {  // a restart resumes from the run's end straight into them: kill as it does
      // (the count was read before the restart: read here, the restart's worker may have
      // claimed the job already and the watch would wait for an attempt that never comes)
      ASSERT_TRUE(watch([&](const sandpile::JobRecord& j) {
        return j.attempts > attemptsBeforeRestart || sandpile::isFinal(j.status);
      }));
      std::this_thread::sleep_for(std::chrono::milliseconds(late(rng)));
    }
    server->kill9();
    ++kills;
    {  // where the kill landed, as the store has it
      sandpile::JobStore store(db);
      const auto job = store.job(id);
      ASSERT_TRUE(job);
      attemptsBeforeRestart = job->attempts;
      if (job->status == sandpile::JobStatus::Successful) ++afterStoring;
      else if (job->progress <= 0) ++inPileOrQueue;
      else if (job->progress < 100) ++stepping;
      else ++afterRun;
    }
    server = std::make_unique<ServerProcess>(killDir.path, options, kNice);
    ASSERT_TRUE(server->started()) << "restart " << k << ":\n" << server->log();
  }
  EXPECT_EQ(kills, 20);
  EXPECT_GE(inPileOrQueue, 1) << "at least one kill before the run (pile build)";
  EXPECT_GE(stepping, 8) << "most kills in the step loop";
  EXPECT_GE(afterRun, 1) << "at least one kill after the run, in its calibration, analysis or storing";

  const json done = waitFinal(*server, id);
  ASSERT_TRUE(hasStatus(done, "successful")) << done.dump() << "\n" << server->log();
  const json refDone = waitFinal(reference, refId);
  ASSERT_TRUE(hasStatus(refDone, "successful")) << refDone.dump();
  const Bits a = bitsOf(reference, refId), b = bitsOf(*server, id);
  EXPECT_EQ(lines(b.series).size(), 2u + 5000u);
  EXPECT_TRUE(a.series == b.series) << "the series differs after 20 kills";
  EXPECT_FALSE(a.state_hash.empty());
  EXPECT_EQ(b.state_hash, a.state_hash);
  std::printf("kills: %d (pile or queue %d, stepping %d, after the run %d, after storing %d)\n", kills,
              inPileOrQueue, stepping, afterRun, afterStoring);
}

// DELETE during the pile build of a big scene (3D, table width 40: its cone fills and settles
// for many seconds) frees the worker within a second.
TEST(Durability, DeleteDuringThePileBuildFreesTheWorkerWithinASecond) {
  TempDir dir;
  ServerProcess server(dir.path, {"--workers", "1"});
  ASSERT_TRUE(server.started()) << server.log();
  const json spec = {{"scene", {{"dimension", 3}, {"table_width", 40}}}, {"run", {{"duration", 1}}}};
  const std::string id = submit(server, dir.path, spec);
  const json running = pollJob(server.url(), id, [](const json& d) { return hasStatus(d, "running"); }, 60s, 20ms);
  ASSERT_TRUE(hasStatus(running, "running")) << running.dump();
  // Well inside the build: the server has computed 1.5 CPU-seconds in it, and the job has no
  // progress yet.
  ASSERT_TRUE(cpuSecondsMore(server, 1.5));
  ASSERT_EQ(get(server.url() + "/jobs/" + id).document().value("progress", -1.0), 0.0) << "still building";
  ASSERT_EQ(busyWorkers(server.url()), 1);
  const double cpu = processCpuSeconds(server.pid());
  const HttpResult dismissed = curl({"-X", "DELETE", server.url() + "/jobs/" + id});
  ASSERT_EQ(dismissed.status, 200) << dismissed.raw;
  const double idle = secondsUntilIdle(server);
  expectFreedWithinTheStop(server, cpu, idle);
  EXPECT_TRUE(hasStatus(get(server.url() + "/jobs/" + id).document(), "dismissed"));
}

TEST(Durability, DeleteDuringTheStepLoopFreesTheWorkerWithinASecond) {
  TempDir dir;
  ServerProcess server(dir.path, {"--workers", "1"});
  ASSERT_TRUE(server.started()) << server.log();
  const std::string id = submit(server, dir.path, smallSpec(5000));
  const json midway = pollJob(server.url(), id, [](const json& d) { return d.value("progress", 0.0) > 1; }, 120s, 20ms);
  ASSERT_GT(midway.value("progress", 0.0), 1) << midway.dump();
  const double cpu = processCpuSeconds(server.pid());
  const HttpResult dismissed = curl({"-X", "DELETE", server.url() + "/jobs/" + id});
  ASSERT_EQ(dismissed.status, 200) << dismissed.raw;
  expectFreedWithinTheStop(server, cpu, secondsUntilIdle(server));
}

// SIGTERM mid-run: the server exits (status 0) within 5 s, having written a final checkpoint
// (the periodic ones are an hour apart here, so it can only be that one); restarted, the job
// resumes from it and ends with the bits of an uninterrupted run.
TEST(Durability, SigtermExitsWithinFiveSecondsAndTheJobResumesBitIdentically) {
  // Progress every 20 ms: at the default 0.5 s a fast machine finishes the run before the
  // poll sees it past 20 %.
  const std::vector<std::string> options = {"--checkpoint-interval", "3600", "--progress-interval", "0.02"};
  TempDir refDir, dir;
  ServerProcess reference(refDir.path, options);
  auto server = std::make_unique<ServerProcess>(dir.path, options);
  ASSERT_TRUE(reference.started() && server->started()) << server->log();
  const std::string refId = submit(reference, refDir.path, smallSpec(150));
  const std::string id = submit(*server, dir.path, smallSpec(150));
  const json midway = pollJob(server->url(), id, [](const json& d) { return d.value("progress", 0.0) > 20; }, 120s, 20ms);
  ASSERT_TRUE(hasStatus(midway, "running")) << midway.dump();
  const ServerProcess::Exit exit = server->signalAndWait(SIGTERM, 10s);
  ASSERT_TRUE(WIFEXITED(exit.status)) << exit.status;
  EXPECT_EQ(WEXITSTATUS(exit.status), 0);  // 1 if its own 4.5 s limit had ended it
  // The bound is the promise (exit within 5 s); it takes tens of milliseconds.
  EXPECT_LT(exit.took.count(), 5.0);
  std::printf("SIGTERM: exited after %.3f s\n", exit.took.count());

  server = std::make_unique<ServerProcess>(dir.path, options);
  ASSERT_TRUE(server->started()) << server->log();
  const json done = waitFinal(*server, id);
  ASSERT_TRUE(hasStatus(done, "successful")) << done.dump() << "\n" << server->log();
  const json results = get(server->url() + "/jobs/" + id + "/results").document();
  EXPECT_EQ(results.value("resumed", false), true) << "it must resume from the final checkpoint";
  EXPECT_GT(results.value("resumed_from_step", 0), 0) << "the step its last attempt started from";
  EXPECT_LE(results.value("resumed_from_step", 0), results.value("steps", 0));  // = when stopped after the loop
  ASSERT_TRUE(hasStatus(waitFinal(reference, refId), "successful"));
  const Bits a = bitsOf(reference, refId), b = bitsOf(*server, id);
  EXPECT_TRUE(a.series == b.series);
  EXPECT_EQ(b.state_hash, a.state_hash);
}

// SIGTERM and SIGINT back to back: the second exits at once (status 1), without waiting.
TEST(Durability, ASecondSignalExitsAtOnce) {
  TempDir dir;
  ServerProcess server(dir.path);
  ASSERT_TRUE(server.started()) << server.log();
  const std::string id = submit(server, dir.path, smallSpec(5000));
  const json midway = pollJob(server.url(), id, [](const json& d) { return d.value("progress", 0.0) > 1; }, 120s, 20ms);
  ASSERT_GT(midway.value("progress", 0.0), 1) << midway.dump();
  const ServerProcess::Exit exit = server.signalAndWait(SIGTERM, 10s, SIGINT);
  ASSERT_TRUE(WIFEXITED(exit.status)) << exit.status;
  EXPECT_EQ(WEXITSTATUS(exit.status), 1);  // not the orderly exit (0)
  // The bound is the promise ("at once": milliseconds), with a margin a loaded machine keeps.
  EXPECT_LT(exit.took.count(), 1.0);
  std::printf("SIGTERM + SIGINT: exited after %.3f s\n", exit.took.count());
}

// A second server on the same store is refused before it resumes anything (it would run the
// first one's jobs too, and both would write their rows); one on the same port with another
// store is refused at the bind (httplib's default SO_REUSEPORT let it share the port). The
// first server's job runs on to its end.
TEST(Durability, ASecondServerOnTheSameStoreOrPortIsRefused) {
  TempDir dir, other;
  ServerProcess server(dir.path, {"--workers", "1"});
  ASSERT_TRUE(server.started()) << server.log();
  const std::string id = submit(server, dir.path, smallSpec(3000));
  ASSERT_TRUE(hasStatus(pollJob(server.url(), id, [](const json& d) { return hasStatus(d, "running"); }, 60s, 20ms),
                        "running"));
  std::string out;
  EXPECT_EQ(runCommand("timeout 20 " + kServer + " --port 0 --db " + (dir.path / "sandpile.db").string() +
                           " --pile-cache " + (other.path / "piles").string(),
                       &out),
            1)
      << out;
  EXPECT_NE(out.find("another sandpile-server is using the store"), std::string::npos) << out;
  out.clear();
  const std::string port = server.url().substr(server.url().rfind(':') + 1);
  EXPECT_EQ(runCommand("timeout 20 " + kServer + " --port " + port + " --db " + (other.path / "other.db").string() +
                           " --pile-cache " + (other.path / "piles").string(),
                       &out),
            1)
      << out;
  EXPECT_NE(out.find("cannot listen on"), std::string::npos) << out;
  EXPECT_TRUE(hasStatus(waitFinal(server, id), "successful")) << server.log();
}

// One worker, a long job running and a second one queued; the queued one is dismissed, the
// server killed and restarted: the dismissed job stays dismissed and never runs (no attempt).
TEST(Durability, ADismissedQueuedJobNeverRunsAfterARestart) {
  TempDir dir;
  const std::vector<std::string> options = {"--workers", "1"};
  auto server = std::make_unique<ServerProcess>(dir.path, options);
  ASSERT_TRUE(server->started()) << server->log();
  const std::string first = submit(*server, dir.path, smallSpec(5000));
  const std::string second = submit(*server, dir.path, smallSpec(5000));
  ASSERT_TRUE(hasStatus(pollJob(server->url(), first, [](const json& d) { return hasStatus(d, "running"); }, 60s, 20ms),
                        "running"));
  ASSERT_EQ(curl({"-X", "DELETE", server->url() + "/jobs/" + second}).status, 200);
  server->kill9();
  server = std::make_unique<ServerProcess>(dir.path, options);
  ASSERT_TRUE(server->started()) << server->log();
  {  // the restart resumed the first job: its worker has begun a second attempt
    sandpile::JobStore store((dir.path / "sandpile.db").string());
    ASSERT_TRUE(waitUntil([&] { return store.job(first)->attempts >= 2; }, 60s, "the first job's second attempt"));
  }
  ASSERT_EQ(curl({"-X", "DELETE", server->url() + "/jobs/" + first}).status, 200);  // frees the worker
  // A job submitted now runs after anything the restart queued (one worker, jobs taken in
  // the order they were queued): once it has finished, the dismissed job would have run.
  const std::string third = submit(*server, dir.path, smallSpec(30));
  ASSERT_TRUE(hasStatus(waitFinal(*server, third), "successful")) << server->log();
  EXPECT_TRUE(hasStatus(get(server->url() + "/jobs/" + second).document(), "dismissed"));
  server->terminate();
  sandpile::JobStore store((dir.path / "sandpile.db").string());
  EXPECT_EQ(store.attempts(second).size(), 0u) << "the dismissed job was started";
  EXPECT_GE(store.attempts(first).size(), 2u);
}

// A job whose run ended the process --max-process-ends (here 2) times is failed at the next
// start with a message saying so, instead of being resumed (and perhaps crashing) again.
TEST(Durability, AJobThatKeepsEndingTheProcessIsFailedNotResumedForEver) {
  TempDir dir;
  const std::vector<std::string> options = {"--max-process-ends", "2"};
  auto server = std::make_unique<ServerProcess>(dir.path, options);
  ASSERT_TRUE(server->started()) << server->log();
  const std::string id = submit(*server, dir.path, smallSpec(5000));
  const std::string db = (dir.path / "sandpile.db").string();
  for (int k = 0; k < 2; ++k) {
    // This process's worker has begun its attempt (the status alone may still be the
    // "running" the previous process left).
    {
      sandpile::JobStore store(db);
      ASSERT_TRUE(waitUntil([&] { return store.job(id)->attempts > k; }, 60s,
                            "attempt " + std::to_string(k + 1) + " in the store"));
    }
    server->kill9();
    server = std::make_unique<ServerProcess>(dir.path, options);
    ASSERT_TRUE(server->started()) << server->log();
  }
  const json failed = waitFinal(*server, id, 60s);
  ASSERT_TRUE(hasStatus(failed, "failed")) << failed.dump();
  EXPECT_NE(failed.value("message", "").find("ended the process 2 times"), std::string::npos) << failed.dump();
  EXPECT_EQ(busyWorkers(server->url()), 0);
}

}  // namespace
