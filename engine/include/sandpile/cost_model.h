// What a job will cost, from its configuration alone, without building anything: the particles
// of the actual initial-pile geometry (the same lattice loops as initial_pile.cpp, counted
// instead of filled), the table, the walls, the fed particles, the steps of the settle, the
// transient and the run, the samples kept, and an estimate of the peak memory. One model for
// every caller: POST /jobs, every child of POST /sweeps, the sweep's CPU-hour estimate and the
// runner. checkCaps() compares it with the service's caps and names the field, the value, the
// bound and why (docs/reliability.md "Input limits").
#pragma once

#include <cstdint>
#include <vector>

#include "sandpile/config.h"

namespace sandpile {

struct CostEstimate {
  // Particles [1].
  double pile_particles = 0;   // lattice sites of the initial pile (before it settles)
  double table_particles = 0;  // fixed table disks (2D) or rim spheres (3D)
  double walls = 0;            // flat bodies: scene.walls (2D), the plate (3D)
  double fed_particles = 0;    // drops over run.transient + run.duration
  double preparation_fed = 0;  // drops of the fed pile preparation over scene.pile.feed_max_time
  double fed_capacity = 0;     // the most fed particles that can stay (infinite without
                               // removal, a table, or with walls; cost_model.cpp)
  double mean_fed_particles = 0;  // fed particles present on average over the run
  double peak_particles = 0;   // pile + table + min(fed + preparation_fed, fed_capacity) (an
                               // upper bound)
  // Steps [1] and work [particle-steps]: particles present per step (the fixed ones included,
  // as Simulation::particleSteps() counts them), summed over the steps.
  double settle_steps = 0;     // scene.pile.settle_time / run.dt (0 without an initial pile)
  // scene.pile.preparation "fed": (feed_max_time + settle_time) / run.dt, its longest feeding
  // (an unconverged pile fails there) and its second settle; 0 for "lattice".
  double preparation_steps = 0;
  double run_steps = 0;        // (run.transient + run.duration) / run.dt
  double steps = 0;            // settle_steps + preparation_steps + run_steps
  // The pile's part, (settle_steps + preparation_steps) x (pile + table): the lattice heap's
  // size (a fed pile holds more, measured 1.2x at w = 80, but converges long before
  // feed_max_time: docs/model.md "The initial pile"). Jobs of one pile fingerprint share it
  // (a sweep counts it once per pile).
  double pile_particle_steps = 0;
  double particle_steps = 0;   // pile_particle_steps + run_steps x (pile + table + mean fed)
  // Series [1].
  double samples = 0;          // rows kept: run.duration / run.sample_interval
  double channels = 0;         // columns per row (t and each observable's columns)
  double fft_samples = 0;      // samples per analysis segment (0 when no spectrum is computed)
  // The kinetic-energy profile (observables.kinetic_energy_profile): its bins, and samples x
  // bins, the values it adds to the series (its columns are in `channels` too) [1].
  double profile_bins = 0;
  double profile_values = 0;
  // Peak memory [bytes], by part.
  double particle_bytes = 0;   // particle arrays, neighbour list, histories, cell list
  double series_bytes = 0;     // the series in memory (with its vectors' growth slack)
  double analysis_bytes = 0;   // FFT buffers and periodograms of the analysis
  double memory_bytes = 0;     // kBaseBytes + the three parts
};

// The process's own footprint under a job (code, libraries, FFTW plans) [bytes]: a small
// job's measured peak is 10 MiB in all (docs/reliability.md "Input limits").
constexpr double kBaseBytes = 8.0 * 1024 * 1024;

// The number of lattice sites the initial pile is filled with (exactly what buildInitialPile
// places before settling; settling only removes what spills off the table).
std::uint64_t initialPileSites(const JobConfig& config);
// The fixed particles makeTable() places: floor(w) disks in 2D, the rim spheres in 3D.
std::uint64_t tableParticles(const SceneConfig& scene);

// The estimate of a valid configuration (validate(config) empty); every value finite.
CostEstimate estimateCost(const JobConfig& config);

// The service's caps on one job (server options; defaults for a 2-core, 23 GB machine running
// two workers, docs/reliability.md "Input limits").
struct ResourceCaps {
  double max_particles = 1.0e6;        // peak particles of one job [1] (--max-particles)
  double max_particle_steps = 2.0e12;  // particle-steps of one job [1] (--max-particle-steps)
  double max_memory_bytes = 4.0 * 1024 * 1024 * 1024;  // peak memory of one job [bytes]
                                                       // (--max-job-memory, in MiB there)
  // Values of one job's kinetic-energy profile, samples x bins [1] (--max-profile-values):
  // 5e7 float64 are 400 MB in the store and twice that in memory while the job runs.
  double max_profile_values = 5.0e7;
};

// Every cap the estimate exceeds, as a field error: the spec field that drives the cost
// (scene.table_width for particles, run.duration for particle-steps, the largest part's field
// for memory), its value with the estimate, and the cap with its server option and why.
std::vector<FieldError> checkCaps(const JobConfig& config, const ResourceCaps& caps);
// The same from an estimate already made.
std::vector<FieldError> checkCaps(const JobConfig& config, const CostEstimate& estimate,
                                  const ResourceCaps& caps);

}  // namespace sandpile
