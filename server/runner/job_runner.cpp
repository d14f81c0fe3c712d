#include "job_runner.h"

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <type_traits>

#include "job_results.h"
#include "jobspec.h"
#include "sandpile/checkpoint.h"
#include "sandpile/initial_pile.h"
#include "sandpile/job_pipeline.h"
#include "sweep.h"

namespace sandpile {
namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

void logLine(const std::string& line) {
  std::fprintf(stderr, "sandpile-server: %s\n", line.c_str());
  std::fflush(stderr);
}

}  // namespace

JobRunner::JobRunner(JobStore& store, RunnerOptions options)
    : store_(store), options_(std::move(options)) {
  for (int i = 0; i < std::max(1, options_.workers); ++i) threads_.emplace_back([this] { work(); });
  watcher_ = std::thread([this] { watchStorage(); });
}

JobRunner::~JobRunner() { stop(); }

void JobRunner::requestStop() {
  {
    std::lock_guard lock(mutex_);
    stopping_ = true;
    stop_requested_ = true;
    for (auto& [id, token] : running_) token->request(StopKind::Suspend);
  }
  wake_.notify_all();
  watch_wake_.notify_all();
}

void JobRunner::stop() {
  requestStop();
  for (auto& t : threads_)
    if (t.joinable()) t.join();
  if (watcher_.joinable()) watcher_.join();
}

template <class F>
auto JobRunner::withRetry(F&& f, const CancelToken* token) -> decltype(f()) {
  const auto t0 = Clock::now();
  double pause = 0.02;
  for (;;) {
    try {
      if constexpr (std::is_void_v<decltype(f())>) {
        f();
        storage_.succeeded(StoragePlace::Store);
        return;
      } else {
        auto result = f();
        storage_.succeeded(StoragePlace::Store);
        return result;
      }
    } catch (const StoreError& e) {
      if (e.storage) {
        // The job's state stays in memory (or in the store as last recorded) while the write
        // waits for room; it gives up only to stop: dismissed, or the server shutting down.
        storage_.failed(StoragePlace::Store, e.what());
        if (stop_requested_ || (token != nullptr && token->requested())) throw;
      } else if (!e.transient || secondsSince(t0) + pause > options_.store_retry_seconds) {
        throw;
      }
      std::this_thread::sleep_for(std::chrono::duration<double>(pause));
      pause = std::min(1.0, 2 * pause);
    }
  }
}

std::optional<std::string> JobRunner::storageRefusal() const {
  if (const auto episode = storage_.episode(StoragePlace::Store)) {
    char lasted[64];
    std::snprintf(lasted, sizeof lasted, "%.1f", episode->seconds);
    return "the store cannot write (" + episode->reason + ", since " + episode->since + ", " + lasted +
           " s): jobs already accepted wait and go on once it can";
  }
  const auto mib = [](double bytes) { return std::to_string(static_cast<long long>(bytes / (1024 * 1024))); };
  const double bytes = static_cast<double>(store_.usedBytes());
  if (bytes >= options_.max_store_bytes)
    return "the store's data takes " + mib(bytes) + " MiB, at its limit of " + mib(options_.max_store_bytes) +
           " MiB (server option --max-store-mib); a finished job's data is reclaimed as docs/reliability.md "
           "\"Storage faults\" says";
  std::error_code ec;
  auto folder = std::filesystem::path(store_.path()).parent_path();
  if (folder.empty()) folder = ".";
  const auto space = std::filesystem::space(folder, ec);
  if (!ec && static_cast<double>(space.available) < options_.min_free_bytes)
    return "the store's filesystem has " + mib(static_cast<double>(space.available)) + " MiB free, under " +
           mib(options_.min_free_bytes) + " MiB (server option --min-free-mib)";
  return std::nullopt;
}

void JobRunner::watchStorage() {
  const auto pause = std::chrono::duration<double>(options_.storage_probe_seconds);
  std::unique_lock lock(mutex_);
  while (!watch_wake_.wait_for(lock, pause, [&] { return stopping_; })) {
    lock.unlock();
    if (storage_.episode(StoragePlace::Store)) {
      try {
        store_.probeWrite();
        storage_.succeeded(StoragePlace::Store);
      } catch (const StoreError& e) {
        if (e.storage) storage_.failed(StoragePlace::Store, e.what());
      } catch (const std::exception&) {
      }
    }
    if (storage_.episode(StoragePlace::PileCache) && !options_.pile_cache.empty()) {
      if (const auto why = probeFolderWrite(options_.pile_cache)) storage_.failed(StoragePlace::PileCache, *why);
      else storage_.succeeded(StoragePlace::PileCache);
    }
    lock.lock();
  }
}

void JobRunner::checkPileCache(const JobConfig& config) {
  if (options_.pile_cache.empty()) return;
  // The cache writes its file and renames it into place, or leaves nothing (pile_cache.cpp):
  // an absent file after a build is a write that failed, and the probe says why.
  std::error_code ec;
  if (std::filesystem::exists(PileCache(options_.pile_cache).pathFor(config), ec)) {
    storage_.succeeded(StoragePlace::PileCache);
    return;
  }
  const auto why = probeFolderWrite(options_.pile_cache);
  storage_.failed(StoragePlace::PileCache,
                  why ? *why : "the pile file was not written to " + options_.pile_cache);
}

// The measured rate from the last jobs this store ran here, so that a restart does not fall back
// to the default rate (the results keep run_seconds and particle_steps_per_second). As for a
// job that finishes now: awake jobs of this server's own workers, of over min_rate_seconds.
void JobRunner::seedRatesFromStore() {
  std::deque<double> found;
  try {
    seedRates(found);
  } catch (const std::exception& e) {
    // Only the estimate's rate is at stake: it starts from the default, as it did before.
    logLine(std::string("the measured rate starts afresh: the store's results could not be read (") + e.what() + ")");
    return;
  }
  std::lock_guard lock(mutex_);
  rates_ = std::move(found);
}

void JobRunner::seedRates(std::deque<double>& found) {
  const std::vector<std::string> ids = store_.idsWithStatus(JobStatus::Successful);
  int looked = 0;
  for (auto it = ids.rbegin(); it != ids.rend() && found.size() < 20 && looked < 200; ++it, ++looked) {
    const std::optional<JobRecord> job = store_.job(*it);
    const std::optional<std::string> text = store_.results(*it);
    if (!job || job->executor != "local" || !text) continue;
    const nlohmann::json results = nlohmann::json::parse(*text, nullptr, false);
    if (!results.is_object()) continue;
    const nlohmann::json seconds = results.value("run_seconds", nlohmann::json()),
                         rate = results.value("particle_steps_per_second", nlohmann::json());
    if (!seconds.is_number() || !(seconds.get<double>() > options_.min_rate_seconds) || !rate.is_number() ||
        !(rate.get<double>() > 0))
      continue;
    const SpecResult spec = parseJobSpec(job->spec_json);
    if (!spec.ok() || spec.config.scene.effects.sleeping || spec.config.scene.effects.freezing) continue;
    found.push_front(rate.get<double>());  // oldest first, as rates_ keeps them
  }
}

void JobRunner::resumeFromStore() {
  seedRatesFromStore();
  // Jobs left running by a killed server first (they resume from their checkpoints), then the
  // accepted ones, each in creation order. An attempt still open belongs to a process that
  // ended during it; a job with max_process_ends of those is not run again.
  for (JobStatus s : {JobStatus::Running, JobStatus::Accepted})
    for (std::int64_t after = 0;;) {
      const std::vector<JobRecord> page = store_.jobs(s, 1000, after);
      for (const JobRecord& job : page) {
        if (job.executor != "local") continue;
        int ended = 0;
        try {
          ended = job.attempts > 0 ? withRetry([&] { return store_.abandonAttempts(job.id); }) : 0;
        } catch (const StoreError& e) {
          // A store that cannot write is waited for; this gives up only when the server stops
          // meanwhile, and the jobs are resumed at the next start.
          if (!e.storage) throw;
          logLine("stopping before every job was resumed: " + std::string(e.what()));
          return;
        }
        if (ended >= options_.max_process_ends)
          fail(job.id, "not resumed: its run ended the process " + std::to_string(ended) +
                           " times (killed, crashed or out of memory; the limit is " +
                           std::to_string(options_.max_process_ends) + ", server option --max-process-ends)");
        else
          enqueue(job.id, job.sweep_id);
      }
      if (page.size() < 1000) break;
      after = page.back().seq;
    }
}

void JobRunner::enqueue(const std::string& id, const std::string& group) {
  {
    std::lock_guard lock(mutex_);
    const std::string& g = group.empty() ? id : group;
    std::deque<std::string>& q = queues_[g];
    if (q.empty()) turns_.push_back(g);
    q.push_back(id);
  }
  wake_.notify_one();
}

bool JobRunner::takeNext(std::string& id) {
  if (turns_.empty()) return false;
  const std::string group = turns_.front();
  turns_.pop_front();
  std::deque<std::string>& q = queues_[group];
  id = q.front();
  q.pop_front();
  if (q.empty()) queues_.erase(group);
  else turns_.push_back(group);  // its next job waits for every other group's turn
  return true;
}

std::size_t JobRunner::queued() const {
  std::lock_guard lock(mutex_);
  std::size_t n = 0;
  for (const auto& [group, q] : queues_) n += q.size();
  return n;
}

double JobRunner::measuredRate(int* jobs) const {
  std::lock_guard lock(mutex_);
  if (jobs) *jobs = static_cast<int>(rates_.size());
  if (rates_.empty()) return 0.0;
  std::vector<double> v(rates_.begin(), rates_.end());
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

bool JobRunner::dismiss(const std::string& id) {
  // The store decides: a final job stays as it is. A worker running the job has its token
  // set, sees it within one step of whatever stage it is in, and stops without storing
  // outputs (the store already refuses them: the job is no longer running).
  if (!store_.setStatus(id, JobStatus::Dismissed, "dismissed by request")) return false;
  std::lock_guard lock(mutex_);
  cancelled_.insert(id);
  if (const auto it = running_.find(id); it != running_.end()) it->second->request(StopKind::Dismiss);
  return true;
}

void JobRunner::work() {
  for (;;) {
    std::string id;
    auto token = std::make_shared<CancelToken>();
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || !turns_.empty(); });
      if (stopping_) return;
      takeNext(id);
      if (cancelled_.count(id)) continue;
      running_[id] = token;
    }
    busy_.fetch_add(1);
    try {
      runJob(id, *token);
    } catch (const StoreError& e) {
      // A write that waited for storage gave up because the job was dismissed or the server
      // stops: nothing of the job is its fault, so it stays as the store last recorded it
      // (a running job resumes from its last checkpoint at the next start).
      if (e.storage) logLine("job " + id + ": left as the store last recorded it (" + e.what() + ")");
      else fail(id, std::string("internal error: ") + e.what());
    } catch (const std::exception& e) {
      fail(id, std::string("internal error: ") + e.what());
    } catch (...) {
      fail(id, "internal error");
    }
    {
      std::lock_guard lock(mutex_);
      running_.erase(id);
    }
    busy_.fetch_sub(1);
  }
}

void JobRunner::fail(const std::string& id, const std::string& message, int attempt) noexcept {
  try {
    withRetry([&] {
      // The store lets a job fail only once it runs (accepted -> failed is not a transition).
      store_.setStatus(id, JobStatus::Running, "failing");
      store_.setStatus(id, JobStatus::Failed, message);
    });
    if (attempt > 0) withRetry([&] { store_.endAttempt(id, attempt, "failed"); });
  } catch (const std::exception& e) {
    try {
      logLine("job " + id + " could not be marked failed (" + message + "): " + e.what());
    } catch (...) {
    }
  } catch (...) {
  }
}

std::optional<std::string> JobRunner::capProblem(const JobConfig& config) const {
  const std::vector<FieldError> over = checkCaps(config, options_.caps);
  if (over.empty()) return std::nullopt;
  std::string why;
  for (const FieldError& e : over) why += (why.empty() ? "" : "; ") + e.path + " = " + e.value + ": " + e.allowed;
  return why;
}

void JobRunner::runJob(const std::string& id, const CancelToken& token) {
  const std::optional<JobRecord> record = withRetry([&] { return store_.job(id); }, &token);
  if (!record || isFinal(record->status) || record->executor != "local") return;
  const SpecResult spec = parseJobSpec(record->spec_json);
  if (!spec.ok()) {
    fail(id, "stored spec no longer valid: " + spec.errors[0].path + " " + spec.errors[0].allowed);
    return;
  }
  const JobConfig& config = spec.config;
  if (const auto why = capProblem(config)) {
    fail(id, "refused before running: " + *why);
    return;
  }
  // The attempt is recorded before anything that could end the process (loading the
  // checkpoint included).
  const int attempt = withRetry([&] { return store_.beginAttempt(id); }, &token);
  const auto endAttempt = [&](const char* outcome) {
    withRetry([&] { store_.endAttempt(id, attempt, outcome); }, &token);
  };

  // A job found running resumes from its checkpoint and the series stored with it; without
  // one, or with a damaged one, it starts again from the start, saying why.
  std::optional<Simulation> resumed;
  std::string warning;
  if (record->status == JobStatus::Running) {
    const auto bytes = withRetry([&] { return store_.checkpoint(id); }, &token);
    if (!bytes) {
      warning = "restarted from the start: no checkpoint was stored";
    } else {
      Series recorded;
      std::string why;
      try {
        recorded = withRetry([&] { return store_.series(id); }, &token);
      } catch (const StoreError& e) {
        if (e.transient) throw;
        why = e.what();
      }
      if (why.empty()) {
        CheckpointLoad load = loadCheckpoint(config, *bytes, std::move(recorded));
        if (load.ok()) resumed.emplace(std::move(*load.simulation));
        else why = load.error;
      }
      if (!resumed) warning = "warning: restarted from the start: " + why;
    }
    if (!resumed) withRetry([&] { store_.discardProgress(id); }, &token);
  }
  const bool started = withRetry([&] {
    return store_.setStatus(id, JobStatus::Running,
                            resumed ? "resumed from its checkpoint at step " +
                                          std::to_string(resumed->stepCount())
                                    : (warning.empty() ? "running" : warning));
  }, &token);
  if (!started) {  // dismissed meanwhile
    endAttempt("dismissed");
    return;
  }
  if (!warning.empty()) logLine("job " + id + ": " + warning);

  JobHooks hooks;
  hooks.cancel = &token;
  hooks.pile_cache = options_.pile_cache;
  hooks.progress_interval = options_.progress_interval;
  hooks.checkpoint_interval = options_.checkpoint_interval;
  std::uint64_t stepsCounted = resumed ? resumed->stepCount() : 0;
  hooks.progress = [&](const JobProgress& p) {
    steps_.fetch_add(p.step - stepsCounted);
    stepsCounted = p.step;
    try {
      store_.setProgress(id, p.percent, p.sim_time, p.steps_per_second, p.eta_seconds);
      storage_.succeeded(StoragePlace::Store);
    } catch (const StoreError& e) {
      // A busy or full store only delays the next progress report.
      if (e.storage) storage_.failed(StoragePlace::Store, e.what());
      else if (!e.transient) throw;
    }
  };
  hooks.checkpoint = [&](const Simulation& sim) {
    const std::vector<std::uint8_t> bytes = sealCheckpoint(sim);
    withRetry([&] { return store_.saveCheckpoint(id, sim.stepCount(), bytes, sim.series()); }, &token);
  };

  const JobRun run = resumed ? sandpile::resumeJob(config, std::move(*resumed), hooks)
                             : sandpile::runJob(config, hooks);
  if (run.timings.pile_built) checkPileCache(config);
  switch (run.outcome) {
    case JobRun::Outcome::Cancelled:
      // Dismissed: the store says so already. Suspended (shutdown): it stays running, with
      // its final checkpoint, and resumes at the next start.
      if (!run.checkpoint_error.empty())
        logLine("job " + id + ": no final checkpoint (it resumes from the previous one): " +
                run.checkpoint_error);
      endAttempt(run.stop == StopKind::Dismiss ? "dismissed" : "suspended");
      return;
    case JobRun::Outcome::Failed:  // nothing of a blown-up run is stored
      fail(id, run.failure, attempt);
      return;
    case JobRun::Outcome::Finished: break;
  }
  // The cost model counts every particle awake at every step; a sleeping or freezing job's
  // rate counted so is 2 to 40 times the awake rate (docs/performance.md), and in the median it
  // would put the estimates of awake jobs as many times too low.
  if (run.timings.run_seconds > options_.min_rate_seconds && !config.scene.effects.sleeping &&
      !config.scene.effects.freezing) {
    std::lock_guard lock(mutex_);
    rates_.push_back(static_cast<double>(run.timings.particle_steps) / run.timings.run_seconds);
    if (rates_.size() > 20) rates_.pop_front();
  }
  JobOutputs outputs;
  outputs.series = run.simulation->series();
  outputs.results_json = jobResults(run).dump(2);
  const SpectrumOutputs spectrum = spectrumOutputs(run.analysis);
  outputs.spectrum_csv = spectrum.csv;
  outputs.spectrum_json = spectrum.json;
  const bool stored = withRetry([&] {
    return store_.finishJob(id, outputs, warning.empty() ? "finished" : "finished (" + warning + ")");
  }, &token);
  endAttempt(stored ? "finished" : "dismissed");
}

}  // namespace sandpile
