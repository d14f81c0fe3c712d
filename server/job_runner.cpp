#include "job_runner.h"

#include <algorithm>
#include <chrono>
#include <exception>
#include <sstream>

#include "analysis_output.h"
#include "job_results.h"
#include "jobspec.h"
#include "sandpile/analysis.h"
#include "sandpile/calibration.h"
#include "sandpile/initial_pile.h"
#include "sandpile/simulation.h"

namespace sandpile {
namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

}  // namespace

JobRunner::JobRunner(JobStore& store, RunnerOptions options)
    : store_(store), options_(std::move(options)) {
  for (int i = 0; i < std::max(1, options_.workers); ++i) threads_.emplace_back([this] { work(); });
}

JobRunner::~JobRunner() { stop(); }

void JobRunner::stop() {
  {
    std::lock_guard lock(mutex_);
    if (stopping_) return;
    stopping_ = true;
  }
  wake_.notify_all();
  for (auto& t : threads_) t.join();
}

void JobRunner::resumeFromStore() {
  // Jobs left running by a killed server first (they resume from their checkpoints), then the
  // accepted ones, each in creation order.
  for (JobStatus s : {JobStatus::Running, JobStatus::Accepted})
    for (std::int64_t after = 0;;) {
      const std::vector<JobRecord> page = store_.jobs(s, 1000, after);
      for (const JobRecord& job : page)
        if (job.executor == "local") enqueue(job.id, job.sweep_id);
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
  // The store decides: a final job stays as it is. A worker running the job sees the flag
  // within one chunk of steps (well under a second) and stops without storing outputs.
  if (!store_.setStatus(id, JobStatus::Dismissed, "dismissed by request")) return false;
  std::lock_guard lock(mutex_);
  cancelled_.insert(id);
  return true;
}

void JobRunner::work() {
  for (;;) {
    std::string id;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || !turns_.empty(); });
      if (stopping_) return;
      takeNext(id);
      if (cancelled_.count(id)) continue;
    }
    busy_.fetch_add(1);
    try {
      runJob(id);
    } catch (const std::exception& e) {
      fail(id, std::string("internal error: ") + e.what());
    } catch (...) {
      fail(id, "internal error");
    }
    busy_.fetch_sub(1);
  }
}

// The store lets a job fail only once it runs (accepted -> failed is not a transition).
void JobRunner::fail(const std::string& id, const std::string& message) {
  store_.setStatus(id, JobStatus::Running, "failing");
  store_.setStatus(id, JobStatus::Failed, message);
}

void JobRunner::runJob(const std::string& id) {
  const std::optional<JobRecord> record = store_.job(id);
  if (!record || isFinal(record->status) || record->executor != "local") return;
  const SpecResult spec = parseJobSpec(record->spec_json);
  if (!spec.ok()) {
    fail(id, "stored spec no longer valid: " + spec.errors[0].path + " " + spec.errors[0].allowed);
    return;
  }
  const JobConfig& config = spec.config;
  auto isCancelled = [&] {
    std::lock_guard lock(mutex_);
    return stopping_ || cancelled_.count(id) > 0;
  };

  const auto t0 = Clock::now();
  RunTimings timings;
  std::optional<Simulation> sim;
  if (record->status == JobStatus::Running) {
    if (const auto bytes = store_.checkpoint(id)) {
      sim.emplace(Simulation::fromCheckpoint(config, *bytes));
      timings.resumed = true;
    }
  }
  if (!store_.setStatus(id, JobStatus::Running,
                        timings.resumed ? "resumed from its checkpoint at step " +
                                              std::to_string(sim->stepCount())
                                        : (record->status == JobStatus::Running
                                               ? "restarted: no checkpoint was stored"
                                               : "running")))
    return;  // dismissed meanwhile
  if (!sim) {
    const auto tPile = Clock::now();
    SimulationState pile = PileCache(options_.pile_cache).get(config, &timings.pile_built);
    timings.pile_seconds = secondsSince(tPile);
    timings.pile_particles = pile.particles.mobileCount();
    sim.emplace(config, std::move(pile));
  }

  // The step loop in chunks short enough to notice a dismissal within a second.
  const auto tRun = Clock::now();
  auto lastProgress = tRun, lastCheckpoint = tRun;
  const std::uint64_t chunk = 500;
  const std::uint64_t startSteps = sim->particleSteps(), firstStep = sim->stepCount();
  std::uint64_t stepsAtLastReport = sim->stepCount();
  while (!sim->finished()) {
    if (isCancelled()) return;
    const std::uint64_t n = std::min<std::uint64_t>(chunk, sim->totalSteps() - sim->stepCount());
    sim->run(n);
    steps_.fetch_add(n);
    if (secondsSince(lastProgress) >= options_.progress_interval) {
      const double el = secondsSince(lastProgress);
      const double rate = static_cast<double>(sim->stepCount() - stepsAtLastReport) / el;
      stepsAtLastReport = sim->stepCount();
      lastProgress = Clock::now();
      const double left = static_cast<double>(sim->totalSteps() - sim->stepCount());
      store_.setProgress(id, 100.0 * sim->stepCount() / sim->totalSteps(), sim->time(), rate,
                         rate > 0 ? left / rate : -1.0);
    }
    if (secondsSince(lastCheckpoint) >= options_.checkpoint_interval) {
      store_.saveCheckpoint(id, sim->stepCount(), sim->checkpoint());
      lastCheckpoint = Clock::now();
    }
  }
  timings.run_seconds = secondsSince(tRun);
  timings.particle_steps = sim->particleSteps() - startSteps;
  if (isCancelled()) return;
  if (timings.run_seconds > 0.5 && sim->failure().empty()) {  // short runs time mostly overhead
    std::lock_guard lock(mutex_);
    rates_.push_back(static_cast<double>(timings.particle_steps) / timings.run_seconds);
    if (rates_.size() > 20) rates_.pop_front();
  }
  if (!sim->failure().empty()) {  // nothing of a blown-up run is stored
    store_.setStatus(id, JobStatus::Failed, sim->failure());
    return;
  }
  store_.setProgress(id, 100.0, sim->time(),
                     timings.run_seconds > 0
                         ? static_cast<double>(sim->stepCount() - firstStep) / timings.run_seconds
                         : 0.0,
                     0.0);

  const auto tCal = Clock::now();
  const ContactCalibration contact = calibrateContacts(config);
  timings.calibration_seconds = secondsSince(tCal);
  const auto tAnalysis = Clock::now();
  const JobAnalysis analysis = analyseSeries(sim->series(), config);
  timings.analysis_seconds = secondsSince(tAnalysis);
  timings.wall_seconds = secondsSince(t0);

  JobOutputs outputs;
  outputs.series = sim->series();
  outputs.results_json = jobResults(*sim, contact, analysis, timings).dump(2);
  if (hasSpectrum(analysis)) {
    std::ostringstream csv;
    writeSpectrumCsv(analysis, csv);
    outputs.spectrum_csv = csv.str();
    outputs.spectrum_json = spectrumJson(analysis).dump();
  }
  store_.finishJob(id, outputs, "finished");
}

}  // namespace sandpile
