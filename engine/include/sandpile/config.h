// Scene and run configuration of the engine: plain structs whose default member initialisers
// are the paper's values (Table 1, 2D column) and the only defaults anywhere in the project.
// Units: m = g = d = 1 (d is the largest particle DIAMETER, physics notes §1); lengths in d,
// times in sqrt(d/g), masses in m, forces in m g, energies in m g d.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "sandpile/analysis_config.h"

namespace sandpile {

// The contact laws, one per slot, chosen by keyword (scene.contact.normal,
// scene.contact.tangential). Every law's name, dimensions, parameters, calibration and schema
// text are its row of the one law table (sandpile/contact_law_table.h); a new law adds a value
// here, a law type (contact_law.h) and a row there (docs/architecture.md).
enum class NormalLaw { SpringDashpot, Spring };
enum class TangentialLaw {
  None,                            // frictionless: no tangential force, no rotation
  ClippedSpring,                   // 2D, the paper's law read as a clipped Coulomb spring
  ClippedSpringDashpot,            // 2D, the same with a tangential dashpot (eta_t > 0)
  ProjectedSpringDashpot,          // 3D, the paper's law with Psi rescaled on slip (LAMMPS)
  ProjectedSpringDashpotUnbounded, // 3D, the paper's law with no limit on the shear Psi (§6)
  LiteralFreeze,                   // 2D, a documented HAZARD for the stability tests only
  ClippedSpringAB2,                // 2D, the clipped spring with u_t by AB2 like the positions
  SignAwareFreeze,                 // 2D, the Theta rule as a freeze that lets the slip unwind
  UnclippedSpring,                 // 2D, the Theta rule dropped: no Coulomb limit at all
};
// The old field scene.effects.friction, still accepted by the job spec and mapped to a
// TangentialLaw by lawsFromLegacy (contact_law_table.h); it is not a law of its own.
enum class FrictionLaw { None, ClippedSpring, LiteralFreeze };
// Time integrators. AdamsBashforth2 is the paper's (§2); the others are for comparison
// (AdamsBashforth3: third order, and stable on undamped oscillations for dt omega < 0.72).
enum class IntegratorKind { AdamsBashforth2, VelocityVerlet, SymplecticEuler, AdamsBashforth3 };
// Accuracy presets (run.accuracy): each names an integrator and a dt chosen from the
// measurements of docs/accuracy-cost.md (presetChoice). Custom: no preset; run.integrator and
// run.dt are whatever the spec says. How explicit fields combine with a preset is the job
// spec's (server/spec/jobspec.cpp, docs/model.md "Accuracy presets").
enum class AccuracyPreset { Paper, Fast, Accurate, Custom };
// Where fed particles are dropped (paper §4.4): above the origin, case (A) uniform over the
// table, case (B) uniform over w_e < |x_f| < w/2.
enum class FeedPosition { Centre, Uniform, Excluded };
// Which particles k_l and k_r count (observables.k_lr_counts; docs/model.md "What k_l and k_r
// count"). Table (the default): the mobile particles over the table, |x| <= w/2, the slopes'
// grains airborne or not, not those that left the table. Pile: only those of them in contact
// with another particle or the table at the sample (the flags x_top uses). All: every mobile
// particle, also one fallen off the table, the definition before issue 16.
enum class KlrCounts { Pile, All, Table };
// What energy k_l and k_r sum (observables.k_lr_energy; docs/model.md "What k_l and k_r
// count"). Total (the default): translational plus rotational, m v^2/2 + I omega^2/2.
// Translational: m v^2/2 only, the reading of "kinetic energy" that leaves out the spin.
enum class KlrEnergy { Total, Translational };

struct ContactParams {
  double k_n = 1.0e4;    // normal spring constant [m g / d]
  double eta_n = 1.0e2;  // normal viscous coefficient [m sqrt(g/d)]
  double k_t = 2.0e3;    // tangential spring constant [m g / d]
  double eta_t = 0.0;    // tangential viscous coefficient [m sqrt(g/d)] (paper's 2D: 0)
  double mu = 0.5;       // Coulomb friction coefficient [1]
  // The laws (contact_law_table.h lists them). Defaults: the paper's 2D laws; paperDefaults(3)
  // gives the 3D paper's projected_spring_dashpot.
  NormalLaw normal = NormalLaw::SpringDashpot;              // scene.contact.normal
  TangentialLaw tangential = TangentialLaw::ClippedSpring;  // scene.contact.tangential
};

// The effects a scene simulates. What is off has no code in the step loop.
struct Effects {
  bool gravity = true;          // constant g = 1 along -y in 2D, along -z in 3D [g]
  // The contact laws are scene.contact.normal and .tangential (the old effects.normal_damping
  // and effects.friction are mapped to them by the job spec: lawsFromLegacy).
  bool rotation = true;         // integrate omega (only with a tangential law)
  bool feeding = true;          // one particle every T
  bool removal = true;          // remove particles that fell off the table
  // 3D only: particles of the initial pile that stayed at rest for freezing.rest_time become
  // immovable (paper §6, "we fix the particles remained in the sandpile for a long time to
  // reduce calculation cost"); docs/model.md "Freezing".
  bool freezing = false;
  // Reversible sleep (docs/model.md "Sleeping"): a particle that stayed at rest for
  // sleeping.rest_time is taken out of the integration and its contacts with other resting
  // particles are no longer evaluated, until something wakes it; with everything asleep the
  // run jumps over the quiet time. Off by default: the paper's scene is always awake.
  bool sleeping = false;
};

// Thresholds of effects.freezing. A particle of the initial pile is at rest while its speed
// and |omega| r both stay below `speed`; one that has been at rest at every freezing check
// (every check_interval) for `rest_time` is moved into the fixed prefix: immovable, never
// integrated, still a contact partner and still part of the pile's surface.
struct FreezingConfig {
  double speed = 1.0e-2;        // rest threshold on |v| and |omega| r [sqrt(g d)]
  double rest_time = 20.0;      // time at rest before a particle is fixed [sqrt(d/g)]
  double check_interval = 0.1;  // time between two rest checks [sqrt(d/g)]
};

// Thresholds of effects.sleeping (docs/model.md "Sleeping"). An awake particle in contact is at
// rest while its speed and |omega| r stay below `speed` at every check (every check_interval);
// after rest_time it falls asleep: its velocities are zeroed, it joins the fixed prefix, and its
// contacts with other sleeping or immovable particles keep their history aside. It wakes (with
// the sleeping particles touching it) when an awake particle faster than `speed` comes within
// `margin` of it, or when the force of its awake contacts (gravity included) differs from the
// one it had when it fell asleep by more than wake_force times its weight. skip: with every
// mobile particle asleep or in free flight, the run jumps to the next event (a drop, a sample,
// a check), moving the free particles in closed form.
// What "at rest" measures for sleeping (scene.sleeping.rest_measure). Speed: |v| and |omega| r
// below `speed` (the first rule). Slip: |v| and the tangential slip of every contact point
// (particles, walls, the 3D plate) below `speed`: a sphere spinning about the normal of its only
// contact moves no contact point and nothing in the paper's laws resists that spin, so it
// never comes below the speed rule's threshold, but it acts on nothing and rests by this one.
enum class RestMeasure { Speed, Slip };

struct SleepingConfig {
  double speed = 1.0e-2;        // rest threshold on |v| and |omega| r [sqrt(g d)]
  double rest_time = 1.0;       // time at rest before a particle sleeps [sqrt(d/g)]
  double check_interval = 0.05; // time between two rest checks [sqrt(d/g)]
  double wake_force = 1.0;      // force change that wakes a sleeper [its weight m g]
  double margin = 0.05;         // gap at which an approaching particle wakes a sleeper [d]
  // How far a wake spreads through touching sleepers: 1, the sleepers touching a woken one;
  // k, k contacts deep; 0, the whole touching group (an island, as Box2D wakes) [contacts]
  int wake_hops = 1;
  RestMeasure rest_measure = RestMeasure::Speed;  // what must stay below `speed` [-]
  // Steps the force test averages: 1, this step's force; 2, the mean of this step's and the
  // step before's, in which a contact force alternating step by step (the chatter of a resting
  // 3D contact) cancels [steps]
  int force_steps = 1;
  bool skip = true;             // jump over quiet time
};

// The mode-memory experiment's feed schedule (paper §4.3, Tables SM1, SM2; docs/analysis.md
// "Mode memory"), scene.feed.pauses. Off by default. When on, feeding stops `cycles` times:
// each stop comes after a feeding time drawn uniformly in [feed_time_min, feed_time_max] T
// (from the run's seed, its own random stream), counted from the end of run.transient for the
// first stop and from the restart before it for the others, and rounded up to a sample; while
// paused no particle is dropped; at every sample of the pause k_l and k_r are computed as
// observables.k_lr does, and the pause ends at the first sample where both are <= k_star (or,
// censored, after max_pause T), with a drop at that step, then one every T. After the last
// cycle feeding goes on to the run's end. The series gets a column "feeding" (1 fed, 0 paused).
struct FeedPauses {
  bool enabled = false;
  std::uint64_t cycles = 350;   // stop/restart cycles; the paper's 139 + 211 data [1]
  double k_star = 1.0e-6;       // k*: the pause ends when k_l, k_r <= k_star [m g d]
  double feed_time_min = 100.0; // feeding time before a stop, lower end [T]
  double feed_time_max = 200.0; // feeding time before a stop, upper end [T]
  double max_pause = 500.0;     // longest pause; a pause this long is censored [T]
};

struct FeedConfig {
  double interval = 5.0;        // T, time between two drops [sqrt(d/g)]
  double height = 20.0;         // H, drop height above the pile's surface at x_f [d]
                                // (3D: H', the drop height above the plate, at the origin)
  FeedPosition position = FeedPosition::Centre;
  double exclusion = 10.0;      // w_e for FeedPosition::Excluded [d]
  FeedPauses pauses;            // the mode-memory experiment's stops (off by default)
};

// How the initial pile is prepared (scene.pile.preparation; docs/model.md "The initial
// pile"). Lattice: the settled lattice heap, as before issue 16. Fed: that heap, then fed with
// the scene's drops at scene.pile.feed_interval until its particle count and slope stop
// drifting, then settled again (sandpile/pile_preparation.h); in 3D the lattice cone, fed
// above the origin and surveyed over the plate.
enum class PilePreparation { Lattice, Fed };

// Initial pile: a hex lattice of polydisperse disks filling a heap of the given slope over
// the table, given small random velocities and left to settle (docs/model.md), and with
// preparation Fed then fed until stationary.
struct PileConfig {
  double slope = 0.5;           // heap slope of the lattice fill [1]
  double lattice_spacing = 1.02;// hex lattice spacing of the fill [d]
  double settle_time = 150.0;   // settling time before the snapshot (Fed: also after the
                                // feeding) [sqrt(d/g)]
  PilePreparation preparation = PilePreparation::Lattice;
  // The seed of the pile (its lattice radii and jitter, and with Fed its drops); absent: the
  // pile comes from run.seed, as before. One pile seed shared by jobs of different run.seed
  // gives them the same initial pile (a sweep's "pile_seeds": "per_replica") [1].
  std::optional<std::uint64_t> seed;
  // Fed only (their own bounds are checked either way):
  double feed_interval = 2.0;   // time between two drops of the preparation [sqrt(d/g)]
  // true: the preparation drops every scene.feed.interval, the run's own T, and feed_interval
  // is not read (preparationFeedInterval); false (the default): every feed_interval [-].
  bool feed_at_run_interval = false;
  double drift_window = 500.0;  // length of one window of the drift test [sqrt(d/g)]
  std::uint64_t drift_windows = 2;  // consecutive quiet window pairs that make convergence [1]
  double count_tolerance = 0.05;    // largest relative change of the window mean count [1]
  double slope_tolerance = 0.1;     // largest change of the window mean slope [1]
  double feed_max_time = 20000.0;   // feeding time after which an unconverged pile fails the
                                    // job [sqrt(d/g)]
};

// A flat wall: the points p with (p - point).normal = 0; particles live on the side the unit
// normal points to. Contacts with a wall use the same laws as particle pairs, the wall being
// an immovable body.
struct Wall {
  double px = 0.0, py = 0.0;    // a point of the wall [d]
  double nx = 0.0, ny = 1.0;    // unit normal into the domain [1]
};

// The dimension (docs/model.md "Dimension"): 2, the paper's disks on a row of fixed disks
// (§2-§5); 3, spheres on a flat circular plate of diameter w in the xy plane with fixed
// spheres of diameter 0.8 on its rim (§6). Gravity is along -y in 2D and -z in 3D. The
// defaults below are the 2D paper's; paperDefaults(3) gives the 3D paper's.
struct SceneConfig {
  int dimension = 2;            // 2 or 3, resolved once when a simulation is built
  double table_width = 20.0;    // w, length of the table (3D: diameter of the plate) [d]
  bool table = true;            // the row of fixed disks of diameter 1 spanning w (3D: the
                                // plate and its rim spheres)
  double radius_min = 0.4;      // smallest radius [d] (diameters uniform in [0.8, 1.0] d)
  double radius_max = 0.5;      // largest radius [d]
  ContactParams contact;
  Effects effects;
  FeedConfig feed;
  PileConfig pile;
  FreezingConfig freezing;      // used only with effects.freezing
  SleepingConfig sleeping;      // used only with effects.sleeping
  std::vector<Wall> walls;      // extra flat walls (none in the paper's scene)
  double removal_depth = 1.0;   // remove particles whose centre falls below y = -removal_depth [d]
                                // (3D: z = -removal_depth)
  double removal_interval = 0.1;// time between two removal passes (effects.removal) [sqrt(d/g)]
  bool initial_pile = true;     // start from the settled initial pile (false: empty table)
};

// Observables, each computed only when requested, sampled every sample_interval.
struct Observables {
  bool x_top = true;            // x of the highest particle in contact [d]
  bool k_lr = true;             // k_l, k_r: kinetic energy of particles with x < -1, x > 1 [m g d]
                                // (which particles: k_lr_counts, at the end)
  bool n_lr = true;             // N_l, N_r: pile particles in -w/2<x<-1.5, 1.5<x<w/2 [1]
  bool count = true;            // number of mobile particles [1]
  bool kinetic_energy = true;   // total kinetic energy of mobile particles [m g d]
  // 3D only (k_lr and n_lr are 2D only): x_top gives the top's cylindrical coordinates
  // rho_top, phi_top in [-pi, pi], z_top; theta is the azimuth of the mean horizontal
  // momentum of the particles above the plate (the avalanche direction, paper §6) [rad].
  bool theta = false;
  // 2D only: the kinetic-energy time-space profile (paper Fig. ts): the kinetic energy of the
  // mobile particles over the table binned along x, one column per bin (ke_bin_0, ...; the
  // bins and what happens to particles off the table: sandpile/kinetic_energy_profile.h) [m g d].
  bool kinetic_energy_profile = false;
  double kinetic_energy_bin = 1.0;  // the profile's bin width along x, at least w / 2000 [d]
  // Which particles k_l and k_r count: on the pile over the table (the default), or all
  // mobile ones (before issue 16; the stored jobs of that time say "all").
  KlrCounts k_lr_counts = KlrCounts::Table;
  // Which energy k_l and k_r sum: translational plus rotational (the default), or
  // translational only.
  KlrEnergy k_lr_energy = KlrEnergy::Total;
};

struct RunConfig {
  double dt = 1.0e-3;           // time step [sqrt(d/g)]
  double duration = 100.0;      // simulated time after the transient [sqrt(d/g)]
  double transient = 0.0;       // simulated time discarded before sampling [sqrt(d/g)]
  double sample_interval = 0.1; // time between samples [sqrt(d/g)]
  std::uint64_t seed = 1;       // seeds radii, lattice jitter and feed positions
  IntegratorKind integrator = IntegratorKind::AdamsBashforth2;
  // The preset the integrator and dt come from; Paper is the defaults above (AB2, 1e-3).
  AccuracyPreset accuracy = AccuracyPreset::Paper;
  double skin = 0.2;            // Verlet skin of the neighbour list [d]
  // Watchdog, checked every watchdog_interval: the run stops with a diagnostic when a state
  // value is not finite, an overlap exceeds this fraction of the smaller diameter, or the
  // kinetic energy per mobile particle exceeds max_kinetic_energy.
  // The checks sample the state; they catch blow-ups, not every peak of a 0.024-long impact.
  // Measured: drops from H = 100 (the paper's §4.4) on w = 20 reach 5 % within 200 time units.
  double max_overlap = 0.1;          // [1] (fraction of the smaller diameter of the pair)
  double max_kinetic_energy = 1e3;   // per mobile particle [m g d]
  double watchdog_interval = 0.1;    // time between two watchdog checks [sqrt(d/g)]
};

struct JobConfig {
  SceneConfig scene;
  RunConfig run;
  Observables observables;
  AnalysisConfig analysis;      // what is computed from the series after the run
};

// One validation problem, with the field path as the job spec spells it
// (e.g. "scene.contact.k_n"), the offending value and the allowed range.
struct FieldError {
  std::string path;
  std::string value;
  std::string allowed;
};

// The paper's parameter set for a dimension: JobConfig{} for 2; for 3 the paper's §6 values
// (k_n 1e4, eta_n 1.4e2, k_t 2.5e3, eta_t 72, mu 0.2, w = 30, H' = 30, pile slope 1.2, the 3D
// observables) with velocity Verlet at dt = 1e-3 instead of the paper's AB2, which the dt
// guard refuses there (docs/model.md "dt guard in 3D"). A job spec's absent fields take
// these (server/spec/jobspec.cpp).
JobConfig paperDefaults(int dimension);

// The seed the initial pile is built from: scene.pile.seed when set, else run.seed.
inline std::uint64_t pileSeed(const JobConfig& config) {
  return config.scene.pile.seed.value_or(config.run.seed);
}

// The time between two drops of the fed preparation [sqrt(d/g)]: scene.pile.feed_interval,
// or with scene.pile.feed_at_run_interval the run's own scene.feed.interval.
inline double preparationFeedInterval(const SceneConfig& scene) {
  return scene.pile.feed_at_run_interval ? scene.feed.interval : scene.pile.feed_interval;
}

// Checks every range; returns all problems, empty when the configuration is valid.
std::vector<FieldError> validate(const JobConfig& config);

// The integrator and dt a preset chooses (Custom has none: it returns the paper's).
struct PresetChoice {
  IntegratorKind integrator;
  double dt;  // [sqrt(d/g)]
};
PresetChoice presetChoice(AccuracyPreset preset);

const char* toString(FrictionLaw);
const char* toString(NormalLaw);
const char* toString(TangentialLaw);
const char* toString(AccuracyPreset);
const char* toString(IntegratorKind);
const char* toString(FeedPosition);
const char* toString(KlrCounts);
const char* toString(RestMeasure);
const char* toString(KlrEnergy);
const char* toString(PilePreparation);

}  // namespace sandpile
