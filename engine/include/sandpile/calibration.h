// Contact calibration: from a scene's parameters, the engine itself simulates a head-on
// collision of a diameter-1 disk with a fixed table disk and of two free diameter-1 disks,
// and the largest stable time step is estimated from the linearised contact.
#pragma once

#include <string>
#include <vector>

#include "sandpile/cancel.h"
#include "sandpile/config.h"

namespace sandpile {

struct RestitutionAtDt {
  double mean = 0, min = 0, max = 0;  // over contact onsets spread across one step
};

struct ContactCalibration {
  // Converged values (dt_converged), where the result no longer depends on dt.
  double restitution_table = 0;   // disk d = 1 on a fixed table disk [1]
  double restitution_pair = 0;    // two free disks d = 1 [1]
  double contact_time = 0;        // disk on table [sqrt(d/g)]
  double dt_converged = 1e-5;     // dt used for the converged values [sqrt(d/g)]
  // The same at the scene's dt, over `onsets` contact onsets spread uniformly across a step.
  RestitutionAtDt restitution_table_at_dt, restitution_pair_at_dt;
  int onsets = 16;
  // Closed form with the non-attractive cut-off (Schwager & Pöschel 2007), table case.
  double restitution_table_closed_form = 0;
  double restitution_pair_closed_form = 0;
  // Largest dt for which the integrator is stable on the stiffest linearised normal contact
  // (two disks of radius_min) [sqrt(d/g)].
  double dt_stable = 0;
  // Rate of change of the tangential oscillation of a disk d = 1 rolling on the table under
  // the scene's integrator and dt, as the engine integrates it (the spring's history by forward
  // Euler in the force): > 0 grows, < 0 decays, 0 neutral [1/sqrt(d/g)].
  double tangential_rate = 0;
};

// Closed-form restitution of the linear spring-dashpot with the non-attractive cut-off.
double restitutionClosedForm(double k_n, double eta_n, double m_eff);

// Spectral radius of one step of the integrator on x'' = -(k/m) x - (c/m) x'.
double amplification(IntegratorKind kind, double dt, double k_over_m, double c_over_m);
// The same for the tangential spring as the engine integrates it: its history u by forward
// Euler inside the force evaluation, the slip velocity by the integrator (a = k u - c v).
// Under AB2 this damps an undamped spring (rate -1.5 for a d = 1 disk on the table at
// dt = 1e-3), where AB2 on (u, v) alone would amplify it (physics notes §3's 0.009).
// ab2_history: the history integrated by AB2 like the positions instead (the law
// clipped_spring_ab2, under run.integrator ab2 only): the force of a step reads that step's u,
// then u advances by -dt (3/2 v - 1/2 v_prev), so the undamped spring is AB2's undamped
// oscillator, unstable at every dt.
double tangentialAmplification(IntegratorKind kind, double dt, double k_over_m, double c_over_m,
                               bool ab2_history = false);

// A set `cancel` stops it (checked every step of its collisions) by throwing Cancelled.
ContactCalibration calibrateContacts(const JobConfig& config, const CancelToken* cancel = nullptr);

// One linearised contact mode and the largest dt for which the scene's integrator is stable
// on it (physics notes §3): x'' = -(k/m) x - (c/m) x'.
struct StabilityLimit {
  std::string mode;        // e.g. "normal spring-dashpot, two disks of radius_min"
  double k_over_m = 0;     // [1/(d/g)]
  double c_over_m = 0;     // [sqrt(g/d)]
  double dt_limit = 0;     // largest stable dt; +inf when stable at every dt [sqrt(d/g)]
  bool unstable_at_every_dt = false;  // it grows at any dt (none of the 2D modes, see docs)
  double rate = 0;         // log(spectral radius)/dt at the scene's dt: < 0 decays [1/sqrt(d/g)]
};
// The modes of a 2D scene: normal and (with friction) tangential with the rotational
// coupling 1 + r^2 m / I = 3, each for the smallest free pair and for the smallest disk
// against an immovable one.
std::vector<StabilityLimit> stabilityLimits(const JobConfig& config);
// The warnings a job's results carry (results.json "warnings"): from the dt guard (run.dt above
// a finite limit is refused in config.cpp; within 20 % of it, or a mode unstable at every dt,
// warns), the hazard friction law literal_freeze, and an accuracy preset that run.integrator or
// run.dt override.
std::vector<std::string> stabilityWarnings(const JobConfig& config);

}  // namespace sandpile
