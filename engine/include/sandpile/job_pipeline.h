// One job from its config to its outputs, the same for sandpile-run, the server's runner and
// the SLURM import: initial pile (from the cache or built) -> step loop -> contact
// calibration -> analysis of the series. No I/O of its own: progress, checkpoints and the
// pile cache's folder come in through JobHooks, and the caller turns JobRun into files or
// store rows (server/results/job_results.h).
//
// Every stage stops within a second of wall time when hooks.cancel is set (the pile's fill and
// settle, each step, each calibration collision step, between the analysis' parts). A
// Suspend stop (service shutdown) hands the simulation to hooks.checkpoint first, when there
// is one, so that the job resumes from there; a Dismiss stop keeps nothing.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <string>

#include "sandpile/analysis.h"
#include "sandpile/calibration.h"
#include "sandpile/cancel.h"
#include "sandpile/config.h"
#include "sandpile/pile_preparation.h"
#include "sandpile/simulation.h"

namespace sandpile {

struct RunTimings {
  double wall_seconds = 0;         // pile + run + calibration + analysis [s]
  double run_seconds = 0;          // the step loop (this process, since start or resume) [s]
  double calibration_seconds = 0;  // [s]
  double analysis_seconds = 0;     // [s]
  double pile_seconds = 0;         // loading or building the initial pile [s]
  bool pile_built = false;         // built now, not taken from the cache
  std::string pile_cache_rejected; // why a cache file of the pile was refused ("" if none was)
  std::size_t pile_particles = 0;  // mobile particles of the initial pile (0 when resumed)
  std::uint64_t particle_steps = 0;  // particle-steps of the step loop timed by run_seconds
  bool resumed = false;            // continued from a checkpoint
  std::uint64_t resumed_from_step = 0;  // the checkpoint's step when resumed, else 0: the step
                                       // loop of run_seconds ran the steps after it
};

// Where the step loop is, for progress reports.
struct JobProgress {
  std::uint64_t step = 0, total_steps = 0;
  double percent = 0;            // 100 step / total_steps [%]
  double sim_time = 0;           // [sqrt(d/g)]
  double steps_per_second = 0;   // since the previous report [1/s]
  double eta_seconds = -1;       // at that speed; -1 when unknown [s]
  std::size_t particles = 0;     // immovable + mobile now
};

enum class JobStage { Pile, Run, Calibration, Analysis };
const char* toString(JobStage stage);

struct JobHooks {
  const CancelToken* cancel = nullptr;  // null: never stopped
  std::string pile_cache;               // folder of the pile cache; "" builds every time
  double progress_interval = 0.5;       // wall seconds between progress calls [s]
  std::function<void(const JobProgress&)> progress;
  // Wall seconds between checkpoint calls during the step loop [s]; the loop also calls it
  // once when it ends (a job killed in the calibration or the analysis does not step again)
  // and at a Suspend stop.
  double checkpoint_interval = 10.0;
  std::function<void(const Simulation&)> checkpoint;
  std::function<void(JobStage)> stage;  // as each stage begins
};

struct JobRun {
  enum class Outcome { Finished, Failed, Cancelled };
  Outcome outcome = Outcome::Finished;
  StopKind stop = StopKind::None;  // why it was cancelled
  std::string failure;             // the watchdog's or the pile preparation's diagnostic when Failed
  std::string checkpoint_error;    // why a Suspend's final checkpoint was not written ("" if it was)
  std::optional<Simulation> simulation;  // the final state (Finished, Failed in the run; not
                                         // set when the pile preparation failed)
  // The fed pile preparation's record (scene.pile.preparation "fed"), built now or read
  // beside the cached pile; a resumed job reads it from the cache and has none when the
  // cache no longer holds it.
  std::optional<PilePreparationRecord> pile_preparation;
  ContactCalibration contact;            // Finished only
  JobAnalysis analysis;                  // Finished only
  RunTimings timings;
};

// The whole job from its start.
JobRun runJob(const JobConfig& config, const JobHooks& hooks);
// The job continued from a resumed simulation (loadCheckpoint(), checkpoint.h).
JobRun resumeJob(const JobConfig& config, Simulation simulation, const JobHooks& hooks);

// The analysis stage alone, for series computed elsewhere (the SLURM import).
JobAnalysis analyseJob(const JobConfig& config, const Series& series, const JobHooks& hooks);

}  // namespace sandpile
