// Range checks of the job configuration: the scene's here, the run's, the analysis's, the
// observables' and the dt guard in config_run_checks.cpp, the checker and the bounds in
// config_checker.h. The paths in the errors are the job spec's (api/job-spec.schema.json); the
// bounds and the schema's minimum/maximum are kept equal by tests/jobspec_test.cpp.
#include "sandpile/config.h"
#include "config_checker.h"
#include "sandpile/contact_law_table.h"

#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

namespace sandpile {
namespace {

using namespace config_checks;

// The law table's constraints (contact_law_table.h): the dimension a law supports and what it
// asks of eta_t.
void checkLaws(const SceneConfig& s, bool etaOk, Checker& check) {
  const TangentialLawInfo& law = lawInfo(s.contact.tangential);
  if (s.dimension == 2 || s.dimension == 3) {
    if (!(s.dimension == 3 ? law.in_3d : law.in_2d)) {
      std::string names;
      for (const TangentialLawInfo& row : tangentialLaws())
        if (s.dimension == 3 ? row.in_3d : row.in_2d)
          names += std::string(names.empty() ? "" : ", ") + "\"" + row.name + "\"";
      check.fail("scene.contact.tangential", law.name,
                 "one of " + names + " with scene.dimension " + std::to_string(s.dimension));
    }
  }
  if (!etaOk) return;
  const std::string with = std::string(" with scene.contact.tangential \"") + law.name + "\"";
  if (law.eta_t == EtaTUse::Zero && s.contact.eta_t != 0)
    check.fail("scene.contact.eta_t", formatNumber(s.contact.eta_t),
               "0" + with + " (it has no tangential dashpot)");
  if (law.eta_t == EtaTUse::Positive && !(s.contact.eta_t > 0))
    check.fail("scene.contact.eta_t", formatNumber(s.contact.eta_t),
               "> 0" + with + " (without a dashpot it is \"clipped_spring\")");
}

// The mode-memory experiment's stops (scene.feed.pauses): their own bounds always (so that a
// spec is refused for a bad value whether or not it is switched on); what they need of the
// scene only when on. The checks that need the run and the analysis are checkFeedPausesRun.
constexpr double kMaxFeedPauseCycles = 1e5;  // 1e5 cycles: 300 x the paper's 350 data
void checkFeedPauses(const SceneConfig& s, Checker& check) {
  const FeedPauses& q = s.feed.pauses;
  check.check("scene.feed.pauses.cycles", static_cast<double>(q.cycles), closed(1.0, kMaxFeedPauseCycles));
  check.check("scene.feed.pauses.k_star", q.k_star, leftOpen(0.0, 1e6));
  const bool minOk = check.check("scene.feed.pauses.feed_time_min", q.feed_time_min, leftOpen(0.0, kMaxTime));
  if (minOk)
    check.check("scene.feed.pauses.feed_time_max", q.feed_time_max, closed(q.feed_time_min, kMaxTime),
                "(lower bound scene.feed.pauses.feed_time_min)");
  else
    check.check("scene.feed.pauses.feed_time_max", q.feed_time_max, leftOpen(0.0, kMaxTime));
  check.check("scene.feed.pauses.max_pause", q.max_pause, leftOpen(0.0, kMaxTime));
  if (!q.enabled) return;
  if (!s.effects.feeding)
    check.fail("scene.feed.pauses.enabled", "true", "false with scene.effects.feeding false (nothing to pause)");
  if (s.dimension == 3)
    check.fail("scene.feed.pauses.enabled", "true", "false with scene.dimension 3 (k_l, k_r are 2D only)");
}

void checkScene(const SceneConfig& s, Checker& check) {
  if (s.dimension != 2 && s.dimension != 3)
    check.fail("scene.dimension", std::to_string(s.dimension), "2 or 3");
  const bool widthOk = check.check("scene.table_width", s.table_width, closed(4.0, 2000.0));
  if (s.dimension == 3) {
    // The 3D scene has its plate, no walls, feeds above the origin and has no hazard law.
    if (!s.walls.empty())
      check.fail("scene.walls", std::to_string(s.walls.size()) + " walls", "none with scene.dimension 3");
    if (s.feed.position != FeedPosition::Centre)
      check.fail("scene.feed.position", toString(s.feed.position), "\"centre\" with scene.dimension 3");
  } else if (s.effects.freezing) {
    check.fail("scene.effects.freezing", "true", "false with scene.dimension 2 (freezing is 3D only)");
  }
  check.check("scene.freezing.speed", s.freezing.speed, leftOpen(0.0, 100.0));
  check.check("scene.freezing.rest_time", s.freezing.rest_time, leftOpen(0.0, kMaxTime));
  check.check("scene.sleeping.speed", s.sleeping.speed, leftOpen(0.0, 100.0));
  check.check("scene.sleeping.rest_time", s.sleeping.rest_time, leftOpen(0.0, kMaxTime));
  check.check("scene.sleeping.wake_force", s.sleeping.wake_force, leftOpen(0.0, 1.0e3));
  check.check("scene.sleeping.margin", s.sleeping.margin, closed(0.0, 1.0));
  check.check("scene.sleeping.wake_hops", s.sleeping.wake_hops, closed(0, 1000));
  check.check("scene.sleeping.force_steps", s.sleeping.force_steps, closed(1, 2));

  const bool rminOk = check.check("scene.radius_min", s.radius_min, leftOpen(0.0, kMaxRadius));
  const bool rmaxOk = check.check("scene.radius_max", s.radius_max, leftOpen(0.0, kMaxRadius));
  if (rminOk && rmaxOk && s.radius_min > s.radius_max) {
    check.fail("scene.radius_min", formatNumber(s.radius_min),
               "<= scene.radius_max (" + formatNumber(s.radius_max) + ")");
  }

  const ContactParams& c = s.contact;
  check.check("scene.contact.k_n", c.k_n, leftOpen(0.0, kMaxStiffness));
  check.check("scene.contact.eta_n", c.eta_n, closed(0.0, kMaxDamping));
  // The Coulomb cap of the clipped spring is mu|F_n|/k_t: k_t = 0 is no spring at all (for no
  // friction, scene.contact.tangential is "none").
  check.check("scene.contact.k_t", c.k_t, leftOpen(0.0, kMaxStiffness));
  const bool etaOk = check.check("scene.contact.eta_t", c.eta_t, closed(0.0, kMaxDamping));
  check.check("scene.contact.mu", c.mu, closed(0.0, kMaxFriction));
  checkLaws(s, etaOk, check);

  const FeedConfig& f = s.feed;
  check.check("scene.feed.interval", f.interval, leftOpen(0.0, kMaxTime));
  check.check("scene.feed.height", f.height, closed(0.0, kMaxHeight));
  // w_e only matters for case (B); there the drop range w_e < |x_f| < w/2 must not be empty.
  if (f.position == FeedPosition::Excluded && widthOk) {
    check.check("scene.feed.exclusion", f.exclusion, {0.0, s.table_width / 2, false, true},
                "(scene.table_width / 2, with feed.position \"excluded\")");
  } else {
    check.check("scene.feed.exclusion", f.exclusion, closed(0.0, kMaxHeight));
  }

  checkFeedPauses(s, check);

  const PileConfig& p = s.pile;
  check.check("scene.pile.slope", p.slope, leftOpen(0.0, 2.0));
  // Neighbouring lattice sites must not overlap: spacing >= the largest diameter.
  if (rmaxOk) {
    check.check("scene.pile.lattice_spacing", p.lattice_spacing,
                closed(2 * s.radius_max, 2.0), "(lower bound 2 * scene.radius_max)");
  } else {
    check.check("scene.pile.lattice_spacing", p.lattice_spacing, leftOpen(0.0, 2.0));
  }
  check.check("scene.pile.settle_time", p.settle_time, closed(0.0, 1e4));

  if (s.walls.size() > kMaxWalls)
    check.fail("scene.walls", std::to_string(s.walls.size()) + " walls",
               "at most " + std::to_string(kMaxWalls) + " walls (each is a contact body of every particle)");
  for (std::size_t i = 0; i < s.walls.size() && i < kMaxWalls; ++i) {
    const Wall& w = s.walls[i];
    const std::string prefix = "scene.walls[" + std::to_string(i) + "]";
    check.check(prefix + ".px", w.px, closed(-kMaxWallOffset, kMaxWallOffset));
    check.check(prefix + ".py", w.py, closed(-kMaxWallOffset, kMaxWallOffset));
    const bool nxOk = check.check(prefix + ".nx", w.nx, closed(-1.0, 1.0));
    const bool nyOk = check.check(prefix + ".ny", w.ny, closed(-1.0, 1.0));
    const double norm = std::hypot(w.nx, w.ny);
    if (nxOk && nyOk && !(std::abs(norm - 1.0) < kUnitNormalTolerance)) {
      check.fail(prefix,
                 "(nx, ny) = (" + formatNumber(w.nx) + ", " + formatNumber(w.ny) +
                     "), |n| = " + formatNumber(norm),
                 "unit normal: |(nx, ny)| = 1 within 1e-9");
    }
  }

  check.check("scene.removal_depth", s.removal_depth, leftOpen(0.0, kMaxHeight));
}

}  // namespace

JobConfig paperDefaults(int dimension) {
  JobConfig c;
  if (dimension != 3) return c;
  SceneConfig& s = c.scene;
  s.dimension = 3;
  s.table_width = 30.0;
  s.contact = {1.0e4, 1.4e2, 2.5e3, 72.0, 0.2, NormalLaw::SpringDashpot,
               TangentialLaw::ProjectedSpringDashpot};
  s.feed.height = 30.0;
  s.pile.slope = 1.2;  // the LAMMPS peer's cone (shared/peer/lammps/in.pile3d_build.lmp)
  c.observables.k_lr = false;
  c.observables.n_lr = false;
  c.observables.theta = true;
  // Not the paper's AB2: at dt = 1e-3 it is above AB2's limit for the 3D tangential dashpot
  // and a 3D pile never comes to rest under it (docs/model.md "dt guard in 3D"); velocity
  // Verlet at the same dt and cost settles it (and is what the LAMMPS peer integrates with).
  c.run.integrator = IntegratorKind::VelocityVerlet;
  c.run.accuracy = AccuracyPreset::Custom;
  return c;
}

std::vector<FieldError> validate(const JobConfig& config) {
  using namespace config_checks;
  Checker check;
  checkScene(config.scene, check);
  checkPilePreparation(config, check);
  checkObservables(config, check);
  const bool sampleOk = checkRun(config.run, check);
  // The effects' own cadences (docs/architecture.md "Effects").
  const bool dtOk = leftOpen(0.0, 0.1).contains(config.run.dt);
  checkInterval("scene.removal_interval", config.scene.removal_interval, config.run, dtOk, check);
  checkInterval("scene.freezing.check_interval", config.scene.freezing.check_interval, config.run,
                dtOk, check);
  checkInterval("scene.sleeping.check_interval", config.scene.sleeping.check_interval, config.run,
                dtOk, check);
  checkAnalysis(config.analysis, config.run, sampleOk, check);
  checkFeedPausesRun(config, check);
  std::vector<FieldError> errors = check.take();
  if (errors.empty()) {  // the limits need valid parameters
    Checker stability;
    checkStability(config, stability);
    errors = stability.take();
  }
  return errors;
}

}  // namespace sandpile
