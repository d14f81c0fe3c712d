// Sweeps on the store and the runner (sweep_service.h): submitting, status, dismissing, and
// the outputs worker that computes each state's results table once (sweep_results.cpp).
#include "sweep_service.h"

#include <algorithm>
#include <cmath>
#include <chrono>
#include <filesystem>
#include <functional>
#include <optional>
#include <set>
#include <stdexcept>

#include "job_cost.h"
#include "jobspec.h"
#include "sandpile/initial_pile.h"

namespace sandpile {

using json = nlohmann::json;

SweepService::SweepService(JobStore& store, JobRunner& runner, SweepOptions options)
    : store_(store), runner_(runner), options_(options), publisher_([this] { publish(); }) {}

SweepService::~SweepService() {
  {
    std::lock_guard lock(outputs_mutex_);
    outputs_stopping_ = true;
  }
  outputs_wake_.notify_all();
  outputs_done_.notify_all();
  publisher_.join();
}

namespace {
// A state of a sweep's children: how many succeeded, how many are final. Both only grow.
std::pair<int, int> generationOf(const std::vector<JobRecord>& children) {
  std::pair<int, int> g{0, 0};
  for (const JobRecord& job : children) {
    g.first += job.status == JobStatus::Successful;
    g.second += isFinal(job.status);
  }
  return g;
}
}  // namespace

std::shared_ptr<const SweepOutputs> SweepService::outputs(const SweepRecord& sweep, double wait_seconds) {
  const std::pair<int, int> wanted = generationOf(store_.sweepJobs(sweep.id));
  std::unique_lock lock(outputs_mutex_);
  const auto fresh = [&]() -> std::shared_ptr<const SweepOutputs> {
    const auto it = outputs_.find(sweep.id);
    if (it != outputs_.end() && it->second->generation.first >= wanted.first &&
        it->second->generation.second >= wanted.second)
      return it->second;
    return nullptr;
  };
  // Ask the worker unless it has the sweep queued or in hand already; a computation that
  // started before the wanted state is followed by one more.
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(wait_seconds);
  const std::uint64_t failures = failures_;
  while (true) {
    if (auto ready = fresh()) return ready;
    if (outputs_stopping_ || failures_ != failures) return nullptr;
    if (!outputs_pending_.count(sweep.id) && !outputs_computing_.count(sweep.id)) {
      outputs_pending_.insert(sweep.id);
      outputs_wake_.notify_one();
    }
    if (outputs_done_.wait_until(lock, deadline) == std::cv_status::timeout) return fresh();
  }
}

void SweepService::publish() {
  while (true) {
    std::string id;
    {
      std::unique_lock lock(outputs_mutex_);
      outputs_wake_.wait(lock, [&] { return outputs_stopping_ || !outputs_pending_.empty(); });
      if (outputs_stopping_) return;
      id = *outputs_pending_.begin();
      outputs_pending_.erase(outputs_pending_.begin());
      outputs_computing_.insert(id);
    }
    auto computed = std::make_shared<SweepOutputs>();
    try {
      const std::optional<SweepRecord> sweep = store_.sweep(id);
      if (!sweep) throw std::runtime_error("no sweep " + id);
      // The state first: results() may see a later one, which is then recomputed once more
      // on the next request, never served as older than it is.
      computed->generation = generationOf(store_.sweepJobs(id));
      computed->results = results(*sweep);
      computed->results_csv = resultsCsv(computed->results);
      computed->alpha_svg = alphaSvg(computed->results, "");
      computed->ratio_svg = alphaVsRatioSvg(computed->results);
    } catch (...) {
      {  // the waiting requests answer without outputs; the next request asks again
        std::lock_guard lock(outputs_mutex_);
        ++failures_;
        outputs_computing_.erase(id);
      }
      outputs_done_.notify_all();
      continue;
    }
    ++computed_;
    {
      std::lock_guard lock(outputs_mutex_);
      outputs_[id] = std::move(computed);
      outputs_computing_.erase(id);
    }
    outputs_done_.notify_all();
  }
}

namespace {
// Whether the pile cache holds a pile's file (a file the cache refuses is rebuilt all the same).
bool inPileCache(const std::string& file) {
  std::error_code ec;
  return std::filesystem::is_regular_file(file, ec);
}
}  // namespace

json SweepService::estimate(const SweepPlan& plan) const {
  // A pile whose cache file is there is read, not built (a file the cache refuses is rebuilt:
  // the estimate is then low by that pile's preparation).
  std::function<bool(const JobConfig&)> cached;
  if (plan.executor == "local" && !runner_.pileCache().empty())  // SLURM jobs have a cache of their own
    cached = [cache = PileCache(runner_.pileCache())](const JobConfig& config) { return inPileCache(cache.pathFor(config)); };
  int jobs = 0;
  const double measured = runner_.measuredRate(&jobs);
  if (measured > 0)
    return estimateSweepCost(plan, measured,
                             "measured: median over the last " + std::to_string(jobs) +
                                 " jobs this server ran",
                             runner_.workers(), cached);
  return estimateSweepCost(plan, options_.default_rate,
                           "default: no job timed on this server yet (--sweep-rate sets it)",
                           runner_.workers(), cached);
}

SweepRecord SweepService::submit(const SweepPlan& plan, const json& estimate,
                                 const std::string& idempotency_key, bool* created) {
  std::vector<SweepChildSpec> children;
  for (const SweepChild& c : plan.children) children.push_back({c.spec_json, c.point, c.replica});
  const SweepRecord record = store_.createSweep(plan.request.dump(), estimate.dump(), plan.executor,
                                                children, idempotency_key, created);
  if (*created && plan.executor == "local")
    for (const JobRecord& job : store_.sweepJobs(record.id)) runner_.enqueue(job.id, record.id);
  return record;
}

json SweepService::status(const SweepRecord& sweep) const {
  const std::vector<JobRecord> children = store_.sweepJobs(sweep.id);
  std::map<JobStatus, int> counts;
  for (JobStatus s : {JobStatus::Accepted, JobStatus::Running, JobStatus::Successful,
                      JobStatus::Failed, JobStatus::Dismissed})
    counts[s] = 0;
  const json estimate = json::parse(sweep.estimate_json);
  const json request = json::parse(sweep.request_json);
  // Progress weighted by each child's estimated cost; the time left by sweepEta.
  double total = 0, done = 0;
  std::string lastFinished;  // RFC 3339 UTC strings of one format: they sort as times
  std::vector<ChildTime> times;
  times.reserve(children.size());
  // A child's cost holds its pile's preparation where it built the pile, or will build it: the
  // first child left of a pile that the cache does not hold yet, as the sweep's estimate counts
  // it (its siblings on that pile then read it from the cache).
  std::set<std::string> toBuild;
  const auto costOf = [&](const JobRecord& job) {
    const ChildCost c = childCost(job);
    bool prepares = true;
    if (job.status == JobStatus::Successful) {
      prepares = childSeconds(job).built_pile;
    } else if (!isFinal(job.status) && !c.pile_file.empty()) {
      prepares = !inPileCache(c.pile_file) && toBuild.insert(c.pile_file).second;
    }
    return prepares ? c.total : c.total - c.pile;
  };
  for (const JobRecord& job : children) {
    ++counts[job.status];
    lastFinished = std::max(lastFinished, job.finished);
    ChildTime t{job.status, costOf(job), isFinal(job.status) ? 1.0 : std::clamp(job.progress / 100.0, 0.0, 1.0),
                job.status == JobStatus::Running ? job.eta_seconds : -1.0,
                job.status == JobStatus::Successful ? childSeconds(job).seconds : -1.0};
    total += t.cost;
    done += t.cost * t.fraction;
    times.push_back(t);
  }
  const bool allFinal = counts[JobStatus::Accepted] == 0 && counts[JobStatus::Running] == 0;
  std::string status;
  if (!sweep.dismissed.empty() && allFinal) status = "dismissed";
  else if (allFinal)
    status = counts[JobStatus::Failed] > 0 ? "failed"
             : counts[JobStatus::Dismissed] > 0 ? "dismissed" : "successful";
  else if (counts[JobStatus::Accepted] == static_cast<int>(children.size())) status = "accepted";
  else status = "running";

  int rateJobs = 0;
  double rate = runner_.measuredRate(&rateJobs);
  if (!(rate > 0)) rate = estimate.contains("rate") && estimate["rate"].is_number() ? estimate["rate"].get<double>() : options_.default_rate;
  json eta = nullptr, etaBasis = nullptr;
  if (allFinal) eta = 0.0;
  else if (sweep.executor == "local" && rate > 0) {
    const SweepEta e = sweepEta(times, runner_.workers(), rate);
    eta = e.seconds;
    etaBasis = e.basis;
  }
  json countsJson = json::object();
  for (const auto& [s, n] : counts) countsJson[toString(s)] = n;
  const std::string self = "/sweeps/" + sweep.id;
  const auto link = [](const std::string& rel, const std::string& href, const std::string& type,
                       const std::string& title) {
    return json{{"rel", rel}, {"href", href}, {"type", type}, {"title", title}};
  };
  return {{"sweepID", sweep.id},
          {"type", "sweep"},
          {"status", status},
          {"created", sweep.created},
          {"dismissed", sweep.dismissed.empty() ? json(nullptr) : json(sweep.dismissed)},
          {"finished", allFinal && !lastFinished.empty() ? json(lastFinished) : json(nullptr)},
          {"executor", sweep.executor},
          {"children", children.size()},
          {"points", estimate.value("points", 0)},
          {"replicas", request.value("replicas", 1)},
          {"counts", countsJson},
          {"progress", total > 0 ? static_cast<int>(std::floor(100.0 * done / total)) : 100},
          {"eta_seconds", eta},
          {"eta_basis", etaBasis},
          {"estimate", estimate},
          {"links",
           json::array({link("self", self, "application/json", "this sweep's status"),
                        link("results", self + "/results?format=json", "application/json", "one row per grid point"),
                        link("results", self + "/results?format=csv", "text/csv", "the same as CSV"),
                        link("alpha", self + "/alpha.svg", "image/svg+xml", "alpha against the feed interval"),
                        link("alpha-vs-ratio", self + "/alpha-vs-ratio.svg", "image/svg+xml", "alpha against T / T* (paper Fig. aTaTs)"),
                        link("jobs", "/jobs?sweep=" + sweep.id, "application/json", "the child jobs")})}};
}

SweepService::ChildCost SweepService::childCost(const JobRecord& job) const {
  {
    std::lock_guard lock(cost_mutex_);
    if (const auto it = costs_.find(job.id); it != costs_.end()) return it->second;
  }
  const JobConfig config = parseJobSpec(job.spec_json).config;
  const JobCostEstimate e = estimateJobCost(config);
  ChildCost cost{e.particle_steps, e.pile_particle_steps,
                 runner_.pileCache().empty() ? std::string() : PileCache(runner_.pileCache()).pathFor(config)};
  std::lock_guard lock(cost_mutex_);
  costs_[job.id] = cost;
  return cost;
}

SweepService::ChildSeconds SweepService::childSeconds(const JobRecord& job) const {
  {
    std::lock_guard lock(cost_mutex_);
    if (const auto it = seconds_.find(job.id); it != seconds_.end()) return it->second;
  }
  ChildSeconds out;
  if (const std::optional<std::string> text = store_.results(job.id)) {
    int estimated = 0, unknown = 0;
    const json results = json::parse(*text, nullptr, false);
    if (results.is_object()) {
      out.seconds = resultSeconds(results, estimated, unknown);
      const json pile = results.value("pile", json::object());
      if (pile.is_object() && pile.contains("built") && pile["built"].is_boolean()) out.built_pile = pile["built"].get<bool>();
    }
    if (!(std::isfinite(out.seconds) && out.seconds > 0)) out.seconds = -1;
  }
  std::lock_guard lock(cost_mutex_);
  seconds_[job.id] = out;
  return out;
}

SweepEta sweepEta(const std::vector<ChildTime>& children, int workers, double rate) {
  double cost = 0, seconds = 0;  // of the successful children that have their seconds
  bool left = false;
  for (const ChildTime& c : children) {
    left = left || c.status == JobStatus::Accepted || c.status == JobStatus::Running;
    if (c.status == JobStatus::Successful && c.seconds > 0 && c.cost > 0) cost += c.cost, seconds += c.seconds;
  }
  if (!left) return {};
  const bool siblings = cost > 0;
  const double perCost = siblings ? seconds / cost : 1.0 / rate;  // [s per particle-step]
  // Each worker's time until it is free: the running children first, then the queued ones.
  std::vector<double> free;
  for (const ChildTime& c : children)
    if (c.status == JobStatus::Running)
      free.push_back(c.eta_seconds >= 0 && std::isfinite(c.eta_seconds) ? c.eta_seconds
                                                                          : c.cost * (1 - c.fraction) * perCost);
  free.resize(std::max<std::size_t>(free.size(), std::max(1, workers)), 0.0);
  for (const ChildTime& c : children)
    if (c.status == JobStatus::Accepted) *std::min_element(free.begin(), free.end()) += c.cost * perCost;
  return {*std::max_element(free.begin(), free.end()), siblings ? "children finished" : "rate"};
}

int SweepService::dismiss(const SweepRecord& sweep) {
  store_.markSweepDismissed(sweep.id);
  int n = 0;
  for (const JobRecord& job : store_.sweepJobs(sweep.id))
    if (!isFinal(job.status) && runner_.dismiss(job.id)) ++n;
  return n;
}

}  // namespace sandpile
