// The job pipeline (sandpile/job_pipeline.h) on its own: every stage stops on its token (the
// pile build, the step loop, the calibration, the analysis), a Suspend hands the simulation
// to the checkpoint hook and the job resumed from those bytes ends with the bits of an
// uninterrupted run; a Dismiss keeps nothing.
#include "sandpile/job_pipeline.h"

#include <gtest/gtest.h>

#include <optional>
#include <vector>

#include "jobspec.h"
#include "small_job.h"
#include "sandpile/checkpoint.h"

namespace sandpile {
namespace {

using test::smallJob;

TEST(JobPipeline, RunsPileRunCalibrationAnalysisInOrder) {
  std::vector<JobStage> stages;
  JobHooks hooks;
  hooks.stage = [&](JobStage s) { stages.push_back(s); };
  const JobRun run = runJob(smallJob(), hooks);
  ASSERT_EQ(run.outcome, JobRun::Outcome::Finished);
  EXPECT_EQ(stages, (std::vector<JobStage>{JobStage::Pile, JobStage::Run, JobStage::Calibration,
                                           JobStage::Analysis}));
  EXPECT_TRUE(run.simulation->finished());
  EXPECT_EQ(run.analysis.samples, run.simulation->series().rows());
  EXPECT_GT(run.contact.restitution_table, 0);
}

// A stop requested as each stage begins ends the job there, with the Cancelled outcome.
TEST(JobPipeline, EveryStageStopsOnItsToken) {
  for (JobStage at : {JobStage::Pile, JobStage::Run, JobStage::Calibration, JobStage::Analysis}) {
    CancelToken token;
    JobHooks hooks;
    hooks.cancel = &token;
    std::vector<JobStage> stages;
    hooks.stage = [&](JobStage s) {
      stages.push_back(s);
      if (s == at) token.request(StopKind::Dismiss);
    };
    int checkpoints = 0;
    hooks.checkpoint = [&](const Simulation&) { ++checkpoints; };
    const JobRun run = runJob(smallJob(), hooks);
    EXPECT_EQ(run.outcome, JobRun::Outcome::Cancelled) << toString(at);
    EXPECT_EQ(run.stop, StopKind::Dismiss);
    EXPECT_EQ(stages.back(), at) << "it went on past " << toString(at);
    // A dismissal writes no checkpoint; only the run's end (reached before the calibration)
    // had one.
    EXPECT_EQ(checkpoints, at == JobStage::Calibration || at == JobStage::Analysis ? 1 : 0) << toString(at);
  }
}

// Suspended in the middle of the step loop: the checkpoint hook gets the simulation at the
// step it stopped, and the job resumed from those bytes ends bit-identically.
TEST(JobPipeline, ASuspendCheckpointsAndTheResumedJobIsBitIdentical) {
  const JobConfig config = smallJob();
  const JobRun whole = runJob(config, JobHooks{});
  ASSERT_EQ(whole.outcome, JobRun::Outcome::Finished);

  CancelToken token;
  JobHooks hooks;
  hooks.cancel = &token;
  hooks.progress_interval = 0;  // a report after every step
  hooks.progress = [&](const JobProgress& p) {
    if (p.step == 1234) token.request(StopKind::Suspend);
  };
  std::optional<std::vector<std::uint8_t>> bytes;
  Series recorded;
  hooks.checkpoint = [&](const Simulation& sim) {
    bytes = sealCheckpoint(sim);
    recorded = sim.series();
  };
  const JobRun stopped = runJob(config, hooks);
  ASSERT_EQ(stopped.outcome, JobRun::Outcome::Cancelled);
  EXPECT_EQ(stopped.stop, StopKind::Suspend);
  EXPECT_TRUE(stopped.checkpoint_error.empty());
  ASSERT_TRUE(bytes);
  EXPECT_EQ(stopped.simulation->stepCount(), 1234u);

  CheckpointLoad load = loadCheckpoint(config, *bytes, recorded);
  ASSERT_TRUE(load.ok()) << load.error;
  const JobRun resumed = resumeJob(config, std::move(*load.simulation), JobHooks{});
  ASSERT_EQ(resumed.outcome, JobRun::Outcome::Finished);
  EXPECT_TRUE(resumed.timings.resumed);
  EXPECT_EQ(resumed.timings.resumed_from_step, 1234u);
  EXPECT_EQ(whole.timings.resumed_from_step, 0u);
  EXPECT_EQ(resumed.simulation->stateHash(), whole.simulation->stateHash());
  EXPECT_EQ(resumed.analysis.samples, whole.analysis.samples);
}

}  // namespace
}  // namespace sandpile
