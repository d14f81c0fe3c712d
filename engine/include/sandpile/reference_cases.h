// Small reference scenes with known answers, shared by the stability tests and the programs
// that plot and measure them (sandpile-accuracy, docs/stability.md, docs/accuracy-cost.md), so
// that what a document shows is what a test asserts.
#pragma once

#include <string>
#include <vector>

#include "sandpile/config.h"
#include "sandpile/simulation.h"

namespace sandpile {

// A disk of diameter 1 on a flat frictional floor (a wall at y = 0) with the paper's 2D
// contact laws and gravity; no table, no pile, no feeding, no observables.
JobConfig diskOnFloorConfig(IntegratorKind integrator, TangentialLaw friction, double duration,
                            double dt = 1e-3);
// The disk resting on the floor (overlap m g / k_n) with velocity vx and spin omega: vx = 1,
// omega = 0 slides (it ends rolling at 2/3 under the clipped law); omega = -2 (1 - slip) rolls
// with a small slip that the stuck tangential spring turns into an oscillation.
SimulationState diskOnFloor(const JobConfig& config, double vx, double omega);

// The disk's motion in windows of `window` time units: for each, its end time, the largest
// slip |v + r omega| inside it and vx at its end.
struct DiskTrace {
  std::vector<double> t, slip, vx;
};
DiskTrace traceDisk(Simulation& sim, double window);

// A small cone of the paper's 3D spheres (plate of diameter 10, no feeding, the cone as built,
// no settling) to be left at rest; its observables off. docs/model.md "dt guard in 3D".
JobConfig coneAtRestConfig();

// The cone left at rest for `duration` under the integrator at dt: kinetic energy per mobile
// sphere sampled every time unit after `from` (mean and largest), and the rotational share of
// the kinetic energy at the end. A steady residue is spheres spinning about z on the plate
// (nothing resists it); a fluctuating excess is integrator chatter. `failure` is the
// watchdog's message, if it stopped the run.
struct RestingEnergy {
  double mean = 0, max = 0, rotational_share = 0;
  std::string failure;
};
RestingEnergy coneAtRest(const SimulationState& cone, IntegratorKind integrator, double dt,
                         double duration = 60, double from = 40);
// The same under a config of coneAtRestConfig()'s scene with another law, integrator or dt.
RestingEnergy coneAtRest(const SimulationState& cone, const JobConfig& config, double from = 40);

}  // namespace sandpile
