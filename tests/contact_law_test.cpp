// Contact laws by keyword (issue 14): the law table against the schema, the explicit mapping of
// the old fields (every stored spec keeps its meaning and its fingerprint), the table's
// constraints, and the closed form of the law added through the table (the paper's 3D shear
// without a cap on Ψ, projected_spring_dashpot_unbounded).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <set>
#include <sstream>
#include <string>

#include "job_store.h"  // withStoredKlrCounts
#include "jobspec.h"
#include "spec_support.h"
#include "schema_support.h"
#include "sandpile/contact_law.h"
#include "sandpile/contact_law_table.h"
#include "sandpile/fingerprint.h"
#include "sandpile/simulation.h"

using namespace sandpile;
using json = nlohmann::json;

namespace {

json schema() { return test::jobSpecSchema(); }

const json& contactNode(const json& s, const char* key) {
  return s["properties"]["scene"]["properties"]["contact"]["properties"][key];
}

using test::errorAt;

}  // namespace

// The schema's enums are exactly the table's names, in the table's order, its descriptions
// the table's, and its defaults are JobConfig's.
TEST(ContactLawTable, SchemaListsExactlyTheTablesNames) {
  const json s = schema();
  std::vector<std::string> normal, tangential;
  for (const NormalLawInfo& row : normalLaws()) normal.push_back(row.name);
  for (const TangentialLawInfo& row : tangentialLaws()) tangential.push_back(row.name);
  EXPECT_EQ(contactNode(s, "normal")["enum"].get<std::vector<std::string>>(), normal);
  EXPECT_EQ(contactNode(s, "tangential")["enum"].get<std::vector<std::string>>(), tangential);
  // Each slot's description lists the table's rows, each with its description, in order.
  EXPECT_NE(contactNode(s, "normal")["description"].get<std::string>().find(lawListText(normalLaws())),
            std::string::npos)
      << "expected the text: " << lawListText(normalLaws());
  EXPECT_NE(contactNode(s, "tangential")["description"].get<std::string>().find(lawListText(tangentialLaws())),
            std::string::npos)
      << "expected the text: " << lawListText(tangentialLaws());
  EXPECT_EQ(contactNode(s, "normal")["default"], toString(JobConfig{}.scene.contact.normal));
  EXPECT_EQ(contactNode(s, "tangential")["default"], toString(JobConfig{}.scene.contact.tangential));
  // Every name parses in a dimension its row supports, and is refused in the other one with
  // the field, the value and the allowed names.
  for (const TangentialLawInfo& row : tangentialLaws()) {
    SCOPED_TRACE(row.name);
    for (int dim : {2, 3}) {
      const bool supported = dim == 3 ? row.in_3d : row.in_2d;
      const double eta_t = row.eta_t == EtaTUse::Zero ? 0.0 : 5.0;
      const SpecResult r = parseJobSpec(
          R"({"scene": {"dimension": )" + std::to_string(dim) + R"(, "contact": {"eta_t": )" +
          std::to_string(eta_t) + R"(, "tangential": ")" + row.name + R"("}}})");
      const FieldError* e = errorAt(r, "scene.contact.tangential");
      if (supported) {
        EXPECT_EQ(e, nullptr) << e->value << ": " << e->allowed;
        EXPECT_EQ(r.config.scene.contact.tangential, row.law);
      } else {
        ASSERT_NE(e, nullptr);
        EXPECT_EQ(e->value, row.name);
        EXPECT_NE(e->allowed.find("with scene.dimension " + std::to_string(dim)), std::string::npos);
      }
    }
  }
}

// The old fields stay accepted (deprecated in the schema, never written) and name the laws
// the engine ran for them before: the fingerprints below are those of base commit ab8280e, so
// stored jobs, checkpoints and cached piles keep theirs.
TEST(ContactLawTable, OldFieldsKeepTheirMeaningAndFingerprints) {
  struct Case {
    const char* spec;
    NormalLaw normal;
    TangentialLaw tangential;
    std::uint64_t run, pile;  // runFingerprint, pileFingerprint at ab8280e
  };
  const Case cases[] = {
      {R"({})", NormalLaw::SpringDashpot, TangentialLaw::ClippedSpring, 0x9a3a5cddf7e21c21ULL,
       0x33688a5552a23e35ULL},
      {R"({"scene": {"effects": {"friction": "none", "normal_damping": false}}})", NormalLaw::Spring,
       TangentialLaw::None, 0xaef6ebaacbd8a89bULL, 0x0ce0e2f204572ebfULL},
      {R"({"scene": {"effects": {"friction": "literal_freeze"}}})", NormalLaw::SpringDashpot,
       TangentialLaw::LiteralFreeze, 0x181c5106a5484f2eULL, 0x315702a5070571b4ULL},
      {R"({"scene": {"contact": {"eta_t": 5}, "effects": {"friction": "clipped_spring"}}})",
       NormalLaw::SpringDashpot, TangentialLaw::ClippedSpringDashpot, 0x11c1f8a64e1fcbbdULL,
       0x51e93bd90c088be1ULL},
      {R"({"scene": {"dimension": 3}})", NormalLaw::SpringDashpot,
       TangentialLaw::ProjectedSpringDashpot, 0x1f7091af51f96a19ULL, 0x73a279fe58ab5facULL},
      {R"({"scene": {"dimension": 3, "effects": {"friction": "none"}}})", NormalLaw::SpringDashpot,
       TangentialLaw::None, 0x01df2e596d6c3a84ULL, 0xccfd2849a5a9abf3ULL},
  };
  for (const Case& c : cases) {
    SCOPED_TRACE(c.spec);
    // A job stored before issue 16 is stored now as the store's schema 4 rewrote it: with
    // observables.k_lr_counts "all", the k_l and k_r it was run with.
    const SpecResult r = parseJobSpec(withStoredKlrCounts(c.spec));
    ASSERT_TRUE(r.ok()) << r.errors[0].path << ": " << r.errors[0].allowed;
    EXPECT_EQ(r.config.observables.k_lr_counts, KlrCounts::All);
    EXPECT_EQ(r.config.scene.contact.normal, c.normal);
    EXPECT_EQ(r.config.scene.contact.tangential, c.tangential);
    EXPECT_EQ(runFingerprint(r.config), c.run);
    EXPECT_EQ(pileFingerprint(r.config), c.pile);
    // The same text submitted now counts the particles over the table: another run in 2D (its
    // checkpoints are not the stored job's), the same pile; 3D has no k_l, k_r.
    const SpecResult now = parseJobSpec(c.spec);
    ASSERT_TRUE(now.ok());
    EXPECT_EQ(now.config.observables.k_lr_counts, KlrCounts::Table);
    EXPECT_EQ(runFingerprint(now.config) == c.run, now.config.scene.dimension == 3);
    EXPECT_EQ(pileFingerprint(now.config), c.pile);
    // The canonical JSON writes the slots, not the old fields, and reads back the same.
    const json canonical = toJson(r.config);
    EXPECT_FALSE(canonical["scene"]["effects"].contains("friction"));
    EXPECT_FALSE(canonical["scene"]["effects"].contains("normal_damping"));
    const SpecResult back = jobSpecFromJson(canonical);
    ASSERT_TRUE(back.ok());
    EXPECT_EQ(runFingerprint(back.config), c.run);
  }
  // The deprecated leaves of the schema are exactly the old fields, with the old names.
  const json effects = schema()["properties"]["scene"]["properties"]["effects"]["properties"];
  EXPECT_TRUE(effects["friction"].value("deprecated", false));
  EXPECT_TRUE(effects["normal_damping"].value("deprecated", false));
  EXPECT_EQ(effects["friction"]["enum"].get<std::set<std::string>>(),
            (std::set<std::string>{toString(FrictionLaw::None), toString(FrictionLaw::ClippedSpring),
                                   toString(FrictionLaw::LiteralFreeze)}));
}

// "clipped_spring" names one law only: an eta_t it would not read is an error, and the
// dashpot law refuses eta_t = 0 (that would be the other law). An old field beside its slot
// is an error too: the spec would say one thing twice.
TEST(ContactLawTable, KeywordsNameOneLawAndSayItOnce) {
  const SpecResult clipped =
      parseJobSpec(R"({"scene": {"contact": {"eta_t": 5, "tangential": "clipped_spring"}}})");
  ASSERT_NE(errorAt(clipped, "scene.contact.eta_t"), nullptr);
  EXPECT_EQ(errorAt(clipped, "scene.contact.eta_t")->value, "5");
  const SpecResult dashpot = parseJobSpec(
      R"({"scene": {"contact": {"eta_t": 0, "tangential": "clipped_spring_dashpot"}}})");
  ASSERT_NE(errorAt(dashpot, "scene.contact.eta_t"), nullptr);
  EXPECT_EQ(errorAt(dashpot, "scene.contact.eta_t")->allowed.substr(0, 3), "> 0");
  const SpecResult twice = parseJobSpec(
      R"({"scene": {"contact": {"tangential": "none"}, "effects": {"friction": "none"}}})");
  ASSERT_NE(errorAt(twice, "scene.effects.friction"), nullptr);
  const SpecResult twiceNormal = parseJobSpec(
      R"({"scene": {"contact": {"normal": "spring"}, "effects": {"normal_damping": false}}})");
  ASSERT_NE(errorAt(twiceNormal, "scene.effects.normal_damping"), nullptr);
  const SpecResult bad = parseJobSpec(R"({"scene": {"contact": {"tangential": "coulomb"}}})");
  ASSERT_NE(errorAt(bad, "scene.contact.tangential"), nullptr);
  EXPECT_NE(errorAt(bad, "scene.contact.tangential")->allowed.find("projected_spring_dashpot_unbounded"),
            std::string::npos);
}

// The law added through the table, against the capped one, on one contact with a fixed normal
// n = z, a fixed normal force and a constant slip v_t = (v, 0, 0) for N steps, then -v.
// Closed form (η_t = 0): the unbounded shear is Ψ_x = -v t exactly while |F_t| saturates at
// μ|F_n|; the capped history stops at |Ψ_x| = μ|F_n|/k_t. After the reversal the capped force
// unwinds at once (F_t,x = -μ|F_n| + k_t v t'), the unbounded one stays at -μ|F_n| until the
// stored shear is below the cap, at t' = N dt - μ|F_n|/(k_t v).
TEST(ContactLawTable, UnboundedShearWindsUpWithoutLimit) {
  const double k_t = 2.5e3, mu = 0.2, dt = 1e-3, v = 0.1, fn = -10.0;  // |F_n| = 10
  const ProjectedSpringDashpot capped{k_t, 0.0, mu, dt};
  const ProjectedSpringDashpotUnbounded unbounded{k_t, 0.0, mu, dt};
  ContactGeometry3Of<double> g{0.0, 0.0, 1.0, 0.01, 0.0, {v, 0.0, 0.0}};
  Vec3Of<double> psiC{0, 0, 0}, psiU{0, 0, 0};
  const int n = 100;  // k_t v N dt = 25 = 12.5 μ|F_n|: far past the cap
  Vec3Of<double> fC{}, fU{};
  for (int s = 0; s < n; ++s) {
    fC = capped.force(g, fn, psiC);
    fU = unbounded.force(g, fn, psiU);
  }
  EXPECT_NEAR(psiU.x, -v * n * dt, 1e-15);
  EXPECT_NEAR(psiC.x, -mu * 10.0 / k_t, 1e-15);
  EXPECT_NEAR(fU.x, -mu * 10.0, 1e-12);
  EXPECT_NEAR(fC.x, -mu * 10.0, 1e-12);
  EXPECT_EQ(psiU.y, 0.0);
  EXPECT_EQ(psiU.z, 0.0);
  // Reverse the slip.
  g.vt = {-v, 0.0, 0.0};
  fC = capped.force(g, fn, psiC);
  EXPECT_NEAR(fC.x, -mu * 10.0 + k_t * v * dt, 1e-12);  // unwinds at once
  psiU = {-v * n * dt, 0, 0};
  const double release = n * dt - mu * 10.0 / (k_t * v);  // 0.092
  const int releaseSteps = static_cast<int>(std::round(release / dt));
  for (int s = 1; s <= n; ++s) {
    fU = unbounded.force(g, fn, psiU);
    if (s < releaseSteps - 1) {
      ASSERT_NEAR(fU.x, -mu * 10.0, 1e-12) << "step " << s;
    }
    if (s == releaseSteps + 1) {
      EXPECT_GT(fU.x, -mu * 10.0 + 0.5 * k_t * v * dt);
    }
  }
  EXPECT_NEAR(psiU.x, 0.0, 1e-15);  // N steps back: the shear has unwound completely
}

// The same law in a scene, chosen by its keyword: a sphere launched at v0 on the plate (no
// spin) slides with the friction force at its cap μ m g, so its slip speed is v0 - 7/2 μ g t
// (I = 2 m r²/5) and the slip reaches v0² / (7 μ g) when the contact point stops, at
// t* = 2 v0 / (7 μ g). The unbounded shear holds that whole slip, and keeps pushing at the cap
// after t* (vx = v0 - μ g t until it has unwound, so at t = 1 vx = v0 - μ g); the capped history
// never holds more than (μ m g + η_t |v_t|) / k_t, and the sphere rolls on at 5/7 v0.
TEST(ContactLawTable, SlidingSphereOnThePlateStoresItsWholeSlip) {
  const double v0 = 0.5, mu = 0.2, k_t = 2500.0, eta_t = 72.0, r = 0.5, m = 1.0, g = 1.0;
  const char* laws[2] = {"projected_spring_dashpot_unbounded", "projected_spring_dashpot"};
  double largest[2] = {0, 0}, vxEnd[2] = {0, 0};
  for (int law = 0; law < 2; ++law) {
    const SpecResult spec = parseJobSpec(
        std::string(R"({"scene": {"dimension": 3, "table_width": 20, "initial_pile": false,
          "contact": {"tangential": ")") + laws[law] + R"("},
          "effects": {"feeding": false, "removal": false}},
        "run": {"duration": 1},
        "observables": {"x_top": false, "theta": false, "count": false, "kinetic_energy": false}})");
    ASSERT_TRUE(spec.ok()) << spec.errors[0].path << ": " << spec.errors[0].allowed;
    ASSERT_EQ(spec.config.scene.contact.eta_t, eta_t);
    SimulationState s;
    s.particles.dimension = 3;
    const std::size_t i = s.particles.addSphere(0, 0, r - m * g / 1.0e4, r, false);  // at rest depth
    s.particles.vx[i] = v0;
    Simulation sim(spec.config, std::move(s));
    while (!sim.finished()) {
      sim.step();
      const std::vector<double>& h = sim.state().wall_history.at(0);
      largest[law] = std::max(largest[law], std::hypot(h[0], h[1], h[2]));
    }
    vxEnd[law] = sim.particles().vx[0];
  }
  const double slip = v0 * v0 / (7 * mu * g);  // 0.179
  EXPECT_NEAR(largest[0], slip, 0.03 * slip);
  EXPECT_NEAR(vxEnd[0], v0 - mu * g * 1.0, 0.02 * v0);
  EXPECT_LE(largest[1], (mu * m * g + eta_t * v0) / k_t);  // 0.0145
  EXPECT_NEAR(vxEnd[1], 5.0 / 7.0 * v0, 0.01 * v0);
}

// Every pair of a normal and a tangential law composes: the kernels of each pair of rows are
// built (in a dimension the tangential law supports), and each normal law's code in the run
// fingerprint is its own, so that no two normal laws share a fingerprint.
TEST(ContactLawTable, EveryNormalLawComposesWithEveryTangentialLaw) {
  std::set<std::uint8_t> codes;
  std::set<std::uint64_t> prints;
  for (const NormalLawInfo& n : normalLaws()) {
    EXPECT_TRUE(codes.insert(n.fingerprint_code).second) << n.name << " shares its code";
    for (const TangentialLawInfo& t : tangentialLaws()) {
      SCOPED_TRACE(std::string(n.name) + " + " + t.name);
      JobConfig c;
      c.scene.dimension = t.in_2d ? 2 : 3;
      c.scene.contact.normal = n.law;
      c.scene.contact.tangential = t.law;
      EXPECT_NE(makeContactForces(c.scene, c.run.dt), nullptr);
      if (t.law == TangentialLaw::ClippedSpring) prints.insert(runFingerprint(c));
    }
  }
  EXPECT_EQ(prints.size(), normalLaws().size());
}
