#include "sandpile/job_pipeline.h"

#include <algorithm>
#include <chrono>
#include <exception>
#include <utility>

#include "sandpile/initial_pile.h"

namespace sandpile {
namespace {

using Clock = std::chrono::steady_clock;

double secondsSince(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

void announce(const JobHooks& hooks, JobStage stage) {
  if (hooks.stage) hooks.stage(stage);
}

// The stages after the pile: step loop, calibration, analysis. Cancelled propagates.
void finish(const JobConfig& config, Simulation& sim, const JobHooks& hooks, JobRun& out,
            Clock::time_point t0) {
  announce(hooks, JobStage::Run);
  const auto tRun = Clock::now();
  auto lastProgress = tRun, lastCheckpoint = tRun;
  const std::uint64_t startParticleSteps = sim.particleSteps(), firstStep = sim.stepCount();
  std::uint64_t stepAtReport = sim.stepCount();
  const bool stepped = !sim.finished();
  while (!sim.finished()) {
    // The token every step, the clock every step: one step of a scene the caps allow takes
    // milliseconds at most, so a stop is seen well within a second.
    throwIfCancelled(hooks.cancel);
    sim.step();
    const auto now = Clock::now();
    if (hooks.progress &&
        std::chrono::duration<double>(now - lastProgress).count() >= hooks.progress_interval) {
      const double el = std::chrono::duration<double>(now - lastProgress).count();
      JobProgress p;
      p.step = sim.stepCount();
      p.total_steps = sim.totalSteps();
      p.percent = 100.0 * static_cast<double>(p.step) / static_cast<double>(p.total_steps);
      p.sim_time = sim.time();
      p.steps_per_second = static_cast<double>(p.step - stepAtReport) / el;
      p.eta_seconds = p.steps_per_second > 0
                          ? static_cast<double>(p.total_steps - p.step) / p.steps_per_second
                          : -1.0;
      p.particles = sim.particleCount();
      stepAtReport = p.step;
      lastProgress = now;
      hooks.progress(p);
    }
    if (hooks.checkpoint &&
        std::chrono::duration<double>(now - lastCheckpoint).count() >= hooks.checkpoint_interval) {
      hooks.checkpoint(sim);
      lastCheckpoint = Clock::now();
    }
  }
  out.timings.run_seconds = secondsSince(tRun);
  out.timings.particle_steps = sim.particleSteps() - startParticleSteps;
  if (!sim.failure().empty()) {  // nothing of a blown-up run is analysed
    out.outcome = JobRun::Outcome::Failed;
    out.failure = sim.failure();
    return;
  }
  if (hooks.progress) {
    JobProgress p;
    p.step = p.total_steps = sim.totalSteps();
    p.percent = 100.0;
    p.sim_time = sim.time();
    p.steps_per_second = out.timings.run_seconds > 0
                             ? static_cast<double>(sim.stepCount() - firstStep) / out.timings.run_seconds
                             : 0.0;
    p.eta_seconds = 0.0;
    p.particles = sim.particleCount();
    hooks.progress(p);
  }
  if (hooks.checkpoint && stepped) hooks.checkpoint(sim);  // the run's end: not stepped again

  announce(hooks, JobStage::Calibration);
  const auto tCal = Clock::now();
  out.contact = calibrateContacts(config, hooks.cancel);
  out.timings.calibration_seconds = secondsSince(tCal);
  announce(hooks, JobStage::Analysis);
  const auto tAnalysis = Clock::now();
  out.analysis = analyseSeries(sim.series(), config, hooks.cancel);
  out.timings.analysis_seconds = secondsSince(tAnalysis);
  out.timings.wall_seconds = secondsSince(t0);
  out.outcome = JobRun::Outcome::Finished;
}

// Runs `body`; a Cancelled from it becomes the Cancelled outcome, after a Suspend's final
// checkpoint of the simulation (when there is one yet).
template <class Body>
void stoppable(const JobHooks& hooks, JobRun& out, Body&& body) {
  try {
    body();
  } catch (const Cancelled& stop) {
    out.outcome = JobRun::Outcome::Cancelled;
    out.stop = stop.kind();
    // Best effort: without it the job resumes from its previous checkpoint, with the same
    // result, so a failure here is reported, not thrown.
    if (stop.kind() == StopKind::Suspend && out.simulation && hooks.checkpoint) {
      try {
        hooks.checkpoint(*out.simulation);
      } catch (const std::exception& e) {
        out.checkpoint_error = e.what();
      }
    }
  }
}

}  // namespace

const char* toString(JobStage stage) {
  switch (stage) {
    case JobStage::Pile: return "pile";
    case JobStage::Run: return "run";
    case JobStage::Calibration: return "calibration";
    case JobStage::Analysis: return "analysis";
  }
  return "?";
}

JobRun runJob(const JobConfig& config, const JobHooks& hooks) {
  JobRun out;
  const auto t0 = Clock::now();
  stoppable(hooks, out, [&] {
    throwIfCancelled(hooks.cancel);
    announce(hooks, JobStage::Pile);
    const auto tPile = Clock::now();
    PileLoad pile;
    try {
      pile = PileCache(hooks.pile_cache).load(config, hooks.cancel);
    } catch (const PilePreparationFailed& e) {  // not converged, or blown up: nothing to run
      out.outcome = JobRun::Outcome::Failed;
      out.failure = e.what();
      out.timings.pile_seconds = secondsSince(tPile);
      return;
    }
    out.timings.pile_seconds = secondsSince(tPile);
    out.timings.pile_built = pile.built;
    out.timings.pile_cache_rejected = pile.rejected;
    out.timings.pile_particles = pile.state.particles.mobileCount();
    out.pile_preparation = std::move(pile.record);
    out.simulation.emplace(config, std::move(pile.state));
    finish(config, *out.simulation, hooks, out, t0);
  });
  return out;
}

JobRun resumeJob(const JobConfig& config, Simulation simulation, const JobHooks& hooks) {
  JobRun out;
  const auto t0 = Clock::now();
  out.timings.resumed = true;
  out.timings.resumed_from_step = simulation.stepCount();
  if (config.scene.pile.preparation == PilePreparation::Fed)
    if (std::optional<PileLoad> pile = PileCache(hooks.pile_cache).read(config)) out.pile_preparation = pile->record;
  out.simulation.emplace(std::move(simulation));
  stoppable(hooks, out, [&] { finish(config, *out.simulation, hooks, out, t0); });
  return out;
}

JobAnalysis analyseJob(const JobConfig& config, const Series& series, const JobHooks& hooks) {
  announce(hooks, JobStage::Analysis);
  return analyseSeries(series, config, hooks.cancel);
}

}  // namespace sandpile
