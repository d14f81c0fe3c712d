// Storage faults against the real sandpile-server (docs/reliability.md "Storage faults", issue
// 33): the store and the pile cache on a 2 MiB tmpfs that twelve jobs fill (no job fails, 507
// while full, /health and /metrics say so, the log once per episode, recovery by itself within
// seconds of the filesystem growing, every result the bits of an uninterrupted run); the pile
// cache's filesystem remounted read-only while the server runs; a store at its --max-store-mib;
// and store files that are not SQLite, damaged or of a newer schema refused at start, untouched.
// The tests that mount need root (CI runs as root) and skip without it.
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "http_curl.h"
#include "job_store.h"
#include "server_harness.h"
#include "storage_health.h"

namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using Clock = std::chrono::steady_clock;
using namespace std::chrono_literals;
using namespace sandpile::test;
using namespace sandpile::test::http;

// A tmpfs of `size` (mount(8) units: "2m") at path, unmounted at the end of the scope.
class Tmpfs {
 public:
  Tmpfs(const fs::path& path, const std::string& size) : path_(path) {
    fs::create_directories(path);
    mounted_ = command("mount -t tmpfs -o size=" + size + " tmpfs " + path.string());
  }
  ~Tmpfs() {
    if (mounted_) command("umount -l " + path_.string());
  }
  Tmpfs(const Tmpfs&) = delete;
  Tmpfs& operator=(const Tmpfs&) = delete;
  bool mounted() const { return mounted_; }
  // mount -o remount,OPTIONS: a new size, ro or rw.
  bool remount(const std::string& options) { return command("mount -o remount," + options + " " + path_.string()); }
  std::string output() const { return output_; }

 private:
  bool command(const std::string& line) {
    output_.clear();
    return runCommand(line, &output_) == 0;
  }
  fs::path path_;
  bool mounted_ = false;
  std::string output_;
};

// A small 2D job of the scenario: w = 10, T = 2; 400 time units sampled every 0.1
// (4000 rows of about 100 KiB a column set), so that a few of them fill 2 MiB.
json smallJob(int seed, int width = 10) {
  return {{"scene", {{"table_width", width}, {"feed", {{"interval", 2}}}, {"pile", {{"settle_time", 10}}}}},
          {"run", {{"duration", 400}, {"transient", 20}, {"sample_interval", 0.1}, {"seed", seed}}},
          {"analysis", {{"spectrum", {{"segment_length", 100}}}, {"fit", {{"f_lo", 0.02}, {"f_hi", 0.5}}}}}};
}

json sweepRequest() {
  return {{"base", smallJob(1)}, {"grid", {{{"field", "scene.feed.interval"}, {"values", {2}}}}}, {"replicas", 1}};
}

HttpResult postSweep(const ServerProcess& server, const fs::path& dir) {
  const fs::path file = dir / "sweep.json";
  std::ofstream(file) << sweepRequest().dump();
  return postFileTo(server.url() + "/sweeps", file);
}

json health(const ServerProcess& server) { return get(server.url() + "/health").document(); }

// The episode of `place` in /health (null when none).
json episodeOf(const json& document, const std::string& place) {
  if (document.contains("storage"))
    for (const json& e : document["storage"])
      if (e.value("place", "") == place) return e;
  return nullptr;
}

// One sample of /metrics by its full name with labels ("-1" when absent), from `body` when
// given (one scrape read for several values), else from a new scrape.
double metric(const ServerProcess& server, const std::string& name, const std::string& body = "") {
  for (const std::string& line : lines(body.empty() ? get(server.url() + "/metrics").body : body))
    if (line.rfind(name + " ", 0) == 0) return std::stod(line.substr(name.size() + 1));
  return -1;
}

double jobsWithStatus(const ServerProcess& server, const std::string& status, const std::string& body = "") {
  return metric(server, "sandpile_jobs{status=\"" + status + "\"}", body);
}

std::size_t count(const std::string& text, const std::string& what) {
  std::size_t n = 0;
  for (std::size_t at = text.find(what); at != std::string::npos; at = text.find(what, at + 1)) ++n;
  return n;
}

// A finished job's bits: its series CSV and its results' state hash.
std::pair<std::string, std::string> bitsOf(const ServerProcess& server, const std::string& id) {
  const HttpResult series = get(server.url() + "/jobs/" + id + "/series");
  EXPECT_EQ(series.status, 200) << series.raw.substr(0, 400);
  const json results = get(server.url() + "/jobs/" + id + "/results").document();
  return {series.body, results.value("state_hash", "")};
}

std::string submitted(const HttpResult& created) {
  EXPECT_EQ(created.status, 201) << created.raw.substr(0, 600);
  return created.document().value("jobID", "");
}

// A job's status document says `status` (a problem document, whose status is a number, does not).
bool statusIs(const json& d, const std::string& status) {
  return d.is_object() && d.contains("status") && d["status"].is_string() && d["status"] == status;
}
bool isSuccessful(const json& d) { return statusIs(d, "successful"); }

// The twelve-job scenario of issue 33: two workers, twelve jobs submitted at once, the store and
// the pile cache on a 2 MiB tmpfs that their series fill.
TEST(StorageFaults, TwelveJobsFillTheDiskNoneFailsAndAllFinishBitIdenticallyOnceItGrows) {
  if (geteuid() != 0) GTEST_SKIP() << "mounts a tmpfs: needs root (CI runs as root)";
  TempDir dir, refDir;
  Tmpfs disk(dir.path / "disk", "2m");
  ASSERT_TRUE(disk.mounted()) << "mount -t tmpfs failed as root: " << disk.output();
  // --min-free-mib 0: the disk is to fill, not to be kept from filling (that is the next test's).
  ServerProcess server(dir.path, {"--db", (dir.path / "disk" / "sandpile.db").string(), "--pile-cache",
                                  (dir.path / "disk" / "piles").string(), "--min-free-mib", "0",
                                  "--checkpoint-interval", "0.5"});
  ASSERT_TRUE(server.started()) << server.log();
  ServerProcess reference(refDir.path);
  ASSERT_TRUE(reference.started()) << reference.log();

  // A job refused with 507 (on a slow machine the disk may fill before all twelve are in) is
  // submitted again once there is room, as a client following Retry-After would.
  std::vector<std::string> ids, refIds;
  std::vector<int> refusedSeeds;
  for (int seed = 1; seed <= 12; ++seed) {
    const HttpResult created = postText(server.url(), dir.path, smallJob(seed).dump());
    if (created.status == 507) refusedSeeds.push_back(seed);
    ids.push_back(created.status == 507 ? "" : submitted(created));
    refIds.push_back(submitted(postText(reference.url(), refDir.path, smallJob(seed).dump())));
  }

  // Full: the store says so, refuses new work with 507 and fails no job.
  ASSERT_TRUE(waitUntil([&] { return !episodeOf(health(server), "store").is_null(); }, 180s,
                        "/health to report the store degraded", 50ms))
      << server.log();
  const json degraded = health(server);
  EXPECT_EQ(degraded.value("status", ""), "degraded") << degraded.dump();
  EXPECT_NE(episodeOf(degraded, "store").value("reason", "").find("full"), std::string::npos) << degraded.dump();
  const HttpResult refused = postText(server.url(), dir.path, smallJob(13).dump());
  expectProblem(refused, 507, "insufficient-storage", "POST /jobs while the store is full");
  EXPECT_FALSE(refused.header("retry-after").empty()) << refused.raw;
  expectProblem(postSweep(server, dir.path), 507, "insufficient-storage", "POST /sweeps while the store is full");
  EXPECT_EQ(metric(server, "sandpile_storage_degraded{place=\"store\"}"), 1);
  EXPECT_GT(metric(server, "sandpile_storage_errors_total{place=\"store\"}"), 0);
  EXPECT_GT(metric(server, "sandpile_store_bytes"), 1.5e6);
  // The workers hold their jobs while they wait: none is dropped back or lost (the counts of
  // one scrape, so that a job ending between two reads cannot make them disagree).
  const std::string counts = get(server.url() + "/metrics").body;
  EXPECT_EQ(jobsWithStatus(server, "failed", counts), 0);
  EXPECT_EQ(jobsWithStatus(server, "accepted", counts) + jobsWithStatus(server, "running", counts),
            static_cast<double>(12 - refusedSeeds.size()) - jobsWithStatus(server, "successful", counts));

  // Space returns: no restart, the episode ends within seconds and every job finishes.
  ASSERT_TRUE(disk.remount("size=64m")) << disk.output();
  const auto grown = Clock::now();
  ASSERT_TRUE(waitUntil([&] { return health(server).value("status", "") == "ok"; }, 60s,
                        "/health ok after the filesystem grew", 20ms))
      << server.log();
  const double recovery = std::chrono::duration<double>(Clock::now() - grown).count();
  std::printf("store writes again %.2f s after the filesystem grew; %zu of 12 jobs refused with 507 at first\n",
              recovery, refusedSeeds.size());
  EXPECT_LT(recovery, 10.0);
  for (int seed : refusedSeeds)
    ids[static_cast<std::size_t>(seed - 1)] = submitted(postText(server.url(), dir.path, smallJob(seed).dump()));
  ASSERT_TRUE(waitUntil([&] { return jobsWithStatus(server, "successful") + jobsWithStatus(server, "failed") == 12; },
                        300s, "the twelve jobs to end", 100ms))
      << server.log();
  EXPECT_EQ(jobsWithStatus(server, "failed"), 0) << get(server.url() + "/jobs?status=failed").body;
  EXPECT_EQ(submitted(postText(server.url(), dir.path, smallJob(13).dump())).size(), 32u);

  for (std::size_t i = 0; i < ids.size(); ++i) {
    ASSERT_TRUE(isSuccessful(pollJob(reference.url(), refIds[i], isSuccessful, 300s, 100ms)));
    const auto got = bitsOf(server, ids[i]);
    const auto want = bitsOf(reference, refIds[i]);
    EXPECT_EQ(got.second, want.second) << "job " << i + 1;
    EXPECT_TRUE(got.first == want.first) << "job " << i + 1 << ": series differ";
  }
  // Said once per episode, not once per retry.
  const std::string log = server.log();
  EXPECT_EQ(count(log, "storage: the store cannot write"), 1u) << log;
  EXPECT_EQ(count(log, "storage: the store writes again"), 1u) << log;
  EXPECT_EQ(count(log, "could not be marked failed"), 0u) << log;
}

// The pile cache's filesystem remounted read-only while the server runs (the store elsewhere):
// a job whose pile is built meanwhile runs and succeeds uncached, /health names the pile cache
// and EROFS; remounted read-write, the episode ends by itself and piles are cached again.
TEST(StorageFaults, APileCacheRemountedReadOnlyCostsACacheNotAJob) {
  if (geteuid() != 0) GTEST_SKIP() << "mounts a tmpfs: needs root (CI runs as root)";
  TempDir dir, refDir;
  Tmpfs piles(dir.path / "piles", "8m");
  ASSERT_TRUE(piles.mounted()) << "mount -t tmpfs failed as root: " << piles.output();
  ServerProcess server(dir.path);  // --pile-cache dir/piles: the tmpfs
  ASSERT_TRUE(server.started()) << server.log();
  ServerProcess reference(refDir.path);
  ASSERT_TRUE(reference.started()) << reference.log();
  const auto pileFiles = [&] {
    std::size_t n = 0;
    for (const auto& entry : fs::directory_iterator(dir.path / "piles"))
      if (entry.path().extension() != ".tmp") ++n;
    return n;
  };

  const std::string first = submitted(postText(server.url(), dir.path, smallJob(1, 10).dump()));
  ASSERT_TRUE(isSuccessful(pollJob(server.url(), first, isSuccessful, 120s, 50ms)));
  ASSERT_EQ(pileFiles(), 1u);

  ASSERT_TRUE(piles.remount("ro")) << piles.output();
  const std::string uncached = submitted(postText(server.url(), dir.path, smallJob(2, 11).dump()));
  const std::string refId = submitted(postText(reference.url(), refDir.path, smallJob(2, 11).dump()));
  ASSERT_TRUE(isSuccessful(pollJob(server.url(), uncached, isSuccessful, 120s, 50ms))) << server.log();
  const json degraded = health(server);
  const json episode = episodeOf(degraded, "pile_cache");
  ASSERT_FALSE(episode.is_null()) << degraded.dump();
  EXPECT_NE(episode.value("reason", "").find("Read-only file system"), std::string::npos) << degraded.dump();
  EXPECT_TRUE(episodeOf(degraded, "store").is_null()) << degraded.dump();
  EXPECT_EQ(metric(server, "sandpile_storage_degraded{place=\"pile_cache\"}"), 1);
  EXPECT_EQ(pileFiles(), 1u);
  // The cache is a cache: new work is still taken, and runs (done before the remount, so that
  // its pile's write, if it has one, fails in this episode and not after it).
  const std::string another = submitted(postText(server.url(), dir.path, smallJob(3, 10).dump()));
  ASSERT_TRUE(isSuccessful(pollJob(server.url(), another, isSuccessful, 120s, 50ms)));

  ASSERT_TRUE(piles.remount("rw")) << piles.output();
  ASSERT_TRUE(waitUntil([&] { return health(server).value("status", "") == "ok"; }, 60s,
                        "/health ok after the remount read-write", 20ms))
      << server.log();
  const std::string cached = submitted(postText(server.url(), dir.path, smallJob(4, 12).dump()));
  ASSERT_TRUE(isSuccessful(pollJob(server.url(), cached, isSuccessful, 120s, 50ms)));
  EXPECT_EQ(pileFiles(), 2u);
  ASSERT_TRUE(isSuccessful(pollJob(reference.url(), refId, isSuccessful, 120s, 50ms)));
  EXPECT_TRUE(bitsOf(server, uncached) == bitsOf(reference, refId));
  EXPECT_EQ(count(server.log(), "storage: the pile cache cannot write"), 1u) << server.log();
}

// An ext4 filesystem on a loop device (no journal, errors=remount-ro) at path: the kernel turns
// it read-only under its open files when told of an error (trigger_fs_error), as after I/O
// errors; remount() is the administrator's repair: unmount, fsck, mount again.
class Ext4Loop {
 public:
  Ext4Loop(const fs::path& image, const fs::path& path) : image_(image), path_(path) {
    fs::create_directories(path);
    ok_ = command("truncate -s 16M " + image.string() + " && mkfs.ext4 -q -O ^has_journal " + image.string()) &&
          mount();
  }
  ~Ext4Loop() {
    if (mounted_) command("umount -l " + path_.string());
  }
  Ext4Loop(const Ext4Loop&) = delete;
  Ext4Loop& operator=(const Ext4Loop&) = delete;
  bool ok() const { return ok_; }
  const std::string& output() const { return output_; }
  // Everything written so far reaches the disk first (syncfs): what the kernel has not written
  // back when it turns a filesystem read-only is lost, as in a power loss (not promised: the
  // store commits with synchronous = NORMAL), and the job would resume from an earlier point.
  bool turnReadOnly() {
    if (!command("sync -f " + path_.string())) return false;
    std::string source;
    if (runCommand("findmnt -n -o SOURCE " + path_.string(), &source) != 0) return false;
    const std::string device = fs::path(source.substr(0, source.find('\n'))).filename().string();
    return command("echo storage_faults_test > /sys/fs/ext4/" + device + "/trigger_fs_error");
  }
  bool repair() {
    mounted_ = !command("umount " + path_.string());
    command("e2fsck -fy " + image_.string());  // 1: errors corrected
    return !mounted_ && mount();
  }

 private:
  bool mount() { return mounted_ = command("mount -o loop,errors=remount-ro " + image_.string() + " " + path_.string()); }
  bool command(const std::string& line) {
    output_.clear();
    return runCommand(line, &output_) == 0;
  }
  fs::path image_, path_;
  bool ok_ = false, mounted_ = false;
  std::string output_;
};

// The store's filesystem turns read-only mid-run (the kernel's errors=remount-ro: a read-only
// remount while the server holds its files, which mount(8) cannot do, EBUSY): the job is not
// failed, POST answers 507, /health says why; SIGTERM still stops the server in order; once the
// filesystem is repaired, the next start resumes the job from its last checkpoint and it ends
// with the bits of an uninterrupted run.
TEST(StorageFaults, AStoreWhoseFilesystemTurnsReadOnlyMidRunLosesNoJob) {
  if (geteuid() != 0) GTEST_SKIP() << "mounts a loop device: needs root (CI runs as root)";
  TempDir dir, refDir;
  Ext4Loop disk(dir.path / "disk.img", dir.path / "disk");
  ASSERT_TRUE(disk.ok()) << "an ext4 loop device as root: " << disk.output();
  const std::vector<std::string> options = {"--db", (dir.path / "disk" / "sandpile.db").string(),
                                            "--checkpoint-interval", "0.2", "--progress-interval", "0.05",
                                            "--min-free-mib", "0"};
  json spec = smallJob(7);
  spec["run"]["duration"] = 2000;  // a few seconds: long enough to be cut mid-run
  ServerProcess reference(refDir.path);
  ASSERT_TRUE(reference.started()) << reference.log();
  const std::string refId = submitted(postText(reference.url(), refDir.path, spec.dump()));
  std::string id;
  {
    ServerProcess server(dir.path, options);
    ASSERT_TRUE(server.started()) << server.log();
    id = submitted(postText(server.url(), dir.path, spec.dump()));
    ASSERT_TRUE(statusIs(pollJob(server.url(), id,
                                 [](const json& d) { return d.is_object() && d.value("progress", 0) >= 20; }, 120s,
                                 20ms),
                         "running"));
    ASSERT_TRUE(disk.turnReadOnly()) << disk.output();
    ASSERT_TRUE(waitUntil([&] { return !episodeOf(health(server), "store").is_null(); }, 60s,
                          "/health to report the store degraded", 20ms))
        << server.log();
    std::printf("store degraded: %s\n", episodeOf(health(server), "store").dump().c_str());
    expectProblem(postText(server.url(), dir.path, smallJob(8).dump()), 507, "insufficient-storage",
                  "POST /jobs on a read-only store");
    EXPECT_TRUE(statusIs(get(server.url() + "/jobs/" + id).document(), "running"));
    EXPECT_TRUE(server.stopWithin(10s)) << server.log();
    const std::string log = server.log();
    EXPECT_EQ(count(log, "storage: the store cannot write"), 1u) << log;
    EXPECT_EQ(count(log, "could not be marked failed"), 0u) << log;
  }
  ASSERT_TRUE(disk.repair()) << disk.output();
  ServerProcess restarted(dir.path, options);
  ASSERT_TRUE(restarted.started()) << restarted.log();
  ASSERT_TRUE(isSuccessful(pollJob(restarted.url(), id, isSuccessful, 180s, 50ms))) << restarted.log();
  ASSERT_TRUE(isSuccessful(pollJob(reference.url(), refId, isSuccessful, 180s, 50ms)));
  EXPECT_TRUE(bitsOf(restarted, id) == bitsOf(reference, refId));
}

// --max-store-mib and --min-free-mib refuse new work with 507 before the disk is full; the jobs
// accepted go on.
TEST(StorageFaults, AStoreAtItsLimitRefusesNewWorkWith507) {
  TempDir dir;
  {
    ServerProcess server(dir.path, {"--min-free-mib", "1073741824"});  // more than any disk has free
    ASSERT_TRUE(server.started()) << server.log();
    const HttpResult refused = postText(server.url(), dir.path, smallJob(1).dump());
    expectProblem(refused, 507, "insufficient-storage", "POST /jobs under --min-free-mib");
    EXPECT_NE(refused.document().value("detail", "").find("--min-free-mib"), std::string::npos) << refused.body;
    EXPECT_EQ(health(server).value("status", ""), "ok");  // nothing failed: a limit, not a fault
  }
  ServerProcess server(dir.path, {"--max-store-mib", "1"});
  ASSERT_TRUE(server.started()) << server.log();
  std::vector<std::string> ids;
  // Each job stores about 0.4 MiB: the store passes 1 MiB within a few.
  for (int seed = 1; metric(server, "sandpile_store_used_bytes") < 1024.0 * 1024; ++seed) {
    ASSERT_LE(seed, 10) << "the store did not grow past 1 MiB";
    ids.push_back(submitted(postText(server.url(), dir.path, smallJob(seed).dump())));
    ASSERT_TRUE(isSuccessful(pollJob(server.url(), ids.back(), isSuccessful, 120s, 50ms)));
  }
  EXPECT_EQ(metric(server, "sandpile_store_limit_bytes"), 1024.0 * 1024);
  const HttpResult refused = postText(server.url(), dir.path, smallJob(99).dump());
  expectProblem(refused, 507, "insufficient-storage", "POST /jobs at --max-store-mib");
  EXPECT_NE(refused.document().value("detail", "").find("--max-store-mib"), std::string::npos) << refused.body;
  expectProblem(postSweep(server, dir.path), 507, "insufficient-storage", "POST /sweeps at --max-store-mib");

  // Reclaiming space: DELETE of a finished job is refused (it dismisses only jobs not yet
  // final) and deletes nothing; DELETE of its outputs deletes its data and keeps the job.
  expectProblem(curl({"-X", "DELETE", server.url() + "/jobs/" + ids.front()}), 409, "job-final",
                "DELETE of a finished job");
  EXPECT_EQ(get(server.url() + "/jobs/" + ids.front() + "/results").status, 200);
  const double before = metric(server, "sandpile_store_used_bytes");
  for (const std::string& id : ids) {
    const HttpResult deleted = curl({"-X", "DELETE", server.url() + "/jobs/" + id + "/outputs"});
    ASSERT_EQ(deleted.status, 200) << deleted.raw;
    EXPECT_NE(deleted.document().value("message", "").find("outputs deleted at"), std::string::npos) << deleted.body;
    EXPECT_EQ(get(server.url() + "/jobs/" + id).document().value("status", ""), "successful");
    EXPECT_EQ(get(server.url() + "/jobs/" + id + "/results").status, 404);
  }
  EXPECT_LT(metric(server, "sandpile_store_used_bytes"), before - 0.3e6 * static_cast<double>(ids.size()));
  // A job long enough (about 10 s) not to be final at once: its outputs cannot be deleted; then
  // dismissed, which is what DELETE /jobs/{id} does to a job not finished.
  json longer = smallJob(100);
  longer["run"]["duration"] = 4000;
  const std::string next = submitted(postText(server.url(), dir.path, longer.dump()));
  expectProblem(curl({"-X", "DELETE", server.url() + "/jobs/" + next + "/outputs"}), 409, "job-not-ready",
                "DELETE of the outputs of a job not finished");
  const HttpResult dismissed = curl({"-X", "DELETE", server.url() + "/jobs/" + next});
  EXPECT_EQ(dismissed.status, 200) << dismissed.raw;
  EXPECT_EQ(dismissed.document().value("status", ""), "dismissed") << dismissed.body;
}

// ---- Bad store files at start -----------------------------------------------------------

std::string bytesOf(const fs::path& path) { return slurp(path); }

// sandpile-server on db: its exit status and what it printed.
int startOn(const fs::path& db, std::string* output) {
  return runCommand("timeout 60 " + std::string(SANDPILE_BIN_DIR) + "/sandpile-server --port 0 --db " +
                        db.string() + " --pile-cache " + (db.parent_path() / "piles").string(),
                    output);
}

// The server refuses db at start with a message naming it and `problem`, and leaves its bytes
// exactly as they were.
void expectRefusedUntouched(const fs::path& db, const std::string& problem) {
  const std::string before = bytesOf(db);
  std::string output;
  EXPECT_EQ(startOn(db, &output), 1) << output;
  EXPECT_NE(output.find(db.string()), std::string::npos) << output;
  EXPECT_NE(output.find(problem), std::string::npos) << output;
  EXPECT_TRUE(bytesOf(db) == before);
}

// A store with one job, closed (its WAL checkpointed into the file).
void makeStore(const fs::path& db) {
  sandpile::JobStore store(db.string());
  store.createJob(smallJob(1).dump(), "");
}

TEST(StorageFaults, AFileThatIsNotSqliteIsRefusedNamingItAndLeftAsItWas) {
  TempDir dir;
  const fs::path db = dir.path / "sandpile.db";
  std::ofstream(db, std::ios::binary) << std::string(5000, 'x') << "not a database";
  expectRefusedUntouched(db, "is not an SQLite database");
}

TEST(StorageFaults, AStoreOfANewerSchemaIsRefusedNamingItAndLeftAsItWas) {
  TempDir dir;
  const fs::path db = dir.path / "sandpile.db";
  makeStore(db);
  {
    // PRAGMA user_version lives at offset 60 of the header, 4 bytes big-endian.
    std::fstream file(db, std::ios::in | std::ios::out | std::ios::binary);
    file.seekp(60);
    const char version[4] = {0, 0, 0, 99};
    file.write(version, 4);
  }
  expectRefusedUntouched(db, "has schema version 99, newer than this build's " +
                                 std::to_string(sandpile::JobStore::kSchemaVersion));
}

TEST(StorageFaults, ADamagedStoreIsRefusedNamingItAndLeftAsItWas) {
  TempDir dir;
  const fs::path db = dir.path / "sandpile.db";
  makeStore(db);
  {
    // Every page after the first (the header's) overwritten: the schema's tables and the job.
    std::string bytes = bytesOf(db);
    ASSERT_GT(bytes.size(), 8192u);
    std::fill(bytes.begin() + 4096, bytes.end(), '\xa5');
    std::ofstream(db, std::ios::binary | std::ios::trunc) << bytes;
  }
  expectRefusedUntouched(db, "is damaged");
}

// ---- The episodes themselves ------------------------------------------------------------

TEST(StorageHealth, AnEpisodeIsLoggedOnceAndEndsOnlyAfterAQuietSuccess) {
  std::vector<std::string> logged;
  sandpile::StorageHealth health([&](const std::string& line) { logged.push_back(line); }, 0.05);
  using sandpile::StoragePlace;
  EXPECT_FALSE(health.episode(StoragePlace::Store));
  health.succeeded(StoragePlace::Store);  // no episode: nothing to end
  for (int i = 0; i < 5; ++i) health.failed(StoragePlace::Store, "disk full");
  ASSERT_TRUE(health.episode(StoragePlace::Store));
  EXPECT_EQ(health.episode(StoragePlace::Store)->reason, "disk full");
  EXPECT_EQ(health.episode(StoragePlace::Store)->errors, 5u);
  EXPECT_FALSE(health.episode(StoragePlace::PileCache));
  health.succeeded(StoragePlace::Store);  // within the quiet time of the last failure
  EXPECT_TRUE(health.episode(StoragePlace::Store));
  EXPECT_EQ(logged.size(), 1u);
  ASSERT_TRUE(waitUntil(
      [&] {
        health.succeeded(StoragePlace::Store);
        return !health.episode(StoragePlace::Store);
      },
      10s, "the episode to end"));
  ASSERT_EQ(logged.size(), 2u);
  EXPECT_NE(logged[0].find("the store cannot write: disk full"), std::string::npos) << logged[0];
  EXPECT_NE(logged[1].find("the store writes again after"), std::string::npos) << logged[1];
  EXPECT_NE(logged[1].find("(5 failed writes)"), std::string::npos) << logged[1];
  health.failed(StoragePlace::Store, "read-only");
  EXPECT_EQ(health.errorsTotal(StoragePlace::Store), 6u);
  EXPECT_EQ(health.episodesTotal(StoragePlace::Store), 2u);
  EXPECT_EQ(logged.size(), 3u);
}

TEST(StorageHealth, AFolderProbeSaysWhyItCannotWrite) {
  TempDir dir;
  EXPECT_FALSE(sandpile::probeFolderWrite((dir.path / "new" / "folder").string()));
  EXPECT_TRUE(fs::is_directory(dir.path / "new" / "folder"));
  EXPECT_TRUE(fs::is_empty(dir.path / "new" / "folder"));  // the probe file is gone
  std::ofstream(dir.path / "file") << "x";
  const auto why = sandpile::probeFolderWrite((dir.path / "file").string());
  ASSERT_TRUE(why);
  EXPECT_NE(why->find(dir.path.string()), std::string::npos) << *why;
}

}  // namespace
