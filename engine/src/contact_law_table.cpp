// The law table (contact_law_table.h) and the factories that compose a scene's ContactModel
// from its rows: the only place the kernels are instantiated.
#include "sandpile/contact_law_table.h"

#include <array>
#include <memory>
#include <stdexcept>

#include "contact_forces_of.h"
#include "sandpile/contact_law.h"

namespace sandpile {
namespace {

// The kernels for tangential law Tangential and the scene's normal law, in the dimensions
// the law supports (only those are instantiated).
template <class Normal, class Tangential, bool In2D, bool In3D>
std::unique_ptr<ContactForces> withNormal(const SceneConfig& s, double dt, bool avx) {
  const ContactModel<Normal, Tangential> model{Normal::from(s.contact),
                                               Tangential::from(s.contact, dt)};
  const bool g = s.effects.gravity;
  if constexpr (In3D) {
    if (s.dimension == 3) {
      const double plate = s.table ? 0.5 * s.table_width : 0.0;
      return std::make_unique<ContactForcesOf<3, Normal, Tangential>>(model, g, avx, plate);
    }
  }
  if constexpr (In2D) {
    if (s.dimension == 2) return std::make_unique<ContactForcesOf<2, Normal, Tangential>>(model, g, avx);
  }
  throw std::invalid_argument(std::string("scene.contact.tangential \"") +
                              lawInfo(s.contact.tangential).name + "\" does not support dimension " +
                              std::to_string(s.dimension));
}

template <class Tangential, bool In2D, bool In3D>
std::unique_ptr<ContactForces> make(const SceneConfig& s, double dt, bool avx) {
  switch (s.contact.normal) {
    case NormalLaw::SpringDashpot: return withNormal<LinearSpringDashpot, Tangential, In2D, In3D>(s, dt, avx);
    case NormalLaw::Spring: return withNormal<LinearSpring, Tangential, In2D, In3D>(s, dt, avx);
  }
  throw std::invalid_argument("scene.contact.normal: not a law of the table");
}

// ---- The table. One row per law; the order is the schema's.

const std::array kNormalLaws{
    NormalLawInfo{NormalLaw::SpringDashpot, "spring_dashpot", true, true,
                  "F_n = max(0, -k_n X - eta_n v_n), paper eq. (dem3)-(dem4): the spring and the "
                  "normal dashpot, never attractive"},
    NormalLawInfo{NormalLaw::Spring, "spring", false, false,
                  "F_n = -k_n X: the spring alone, elastic (eta_n is not read)"},
};

const std::array kTangentialLaws{
    TangentialLawInfo{TangentialLaw::ClippedSpring, "clipped_spring", true, false, true,
                      EtaTUse::Zero, false, 1,
                      "2D, the paper's law read as a clipped Coulomb spring: u_t integrates the "
                      "slip and |k_t u_t| <= mu |F_n| is enforced by clipping (physics notes 2); "
                      "needs eta_t = 0",
                      &make<ClippedCoulombSpring, true, false>},
    TangentialLawInfo{TangentialLaw::ClippedSpringDashpot, "clipped_spring_dashpot", true, false,
                      true, EtaTUse::Positive, false, 1,
                      "2D, the clipped spring with a tangential dashpot: k_t u_t - eta_t v_t "
                      "clipped to mu |F_n|, u_t set to match (LAMMPS gran/hooke/history); needs "
                      "eta_t > 0",
                      &make<ClippedCoulombSpringDashpot, true, false>},
    TangentialLawInfo{TangentialLaw::ProjectedSpringDashpot, "projected_spring_dashpot", false,
                      true, true, EtaTUse::Any, false, 1,
                      "3D, the paper's law (section 6) as LAMMPS gran/hooke/history: the history "
                      "Psi kept in the tangent plane, k_t Psi - eta_t v_t capped at mu |F_n| and "
                      "Psi rescaled to the cap on slip",
                      &make<ProjectedSpringDashpot, false, true>},
    TangentialLawInfo{TangentialLaw::ProjectedSpringDashpotUnbounded,
                      "projected_spring_dashpot_unbounded", false, true, true, EtaTUse::Any,
                      false, 3,
                      "3D, the paper's law as written (section 6: no limit on the shear in 3D): "
                      "as projected_spring_dashpot, but Psi is never rescaled, so it winds up "
                      "without bound during a slip while |F_t| stays at mu |F_n|",
                      &make<ProjectedSpringDashpotUnbounded, false, true>},
    TangentialLawInfo{TangentialLaw::None, "none", true, true, false, EtaTUse::Ignored, false, 0,
                      "frictionless: no tangential force and no rotation (k_t, eta_t, mu are not "
                      "read)",
                      &make<Frictionless, true, true>},
    TangentialLawInfo{TangentialLaw::LiteralFreeze, "literal_freeze", true, false, true,
                      EtaTUse::Zero, true, 2,
                      "2D, a HAZARD for stability tests only, never for physics: the paper's "
                      "Theta rule read literally (u_t frozen at the cap, not clipped), under "
                      "which a sliding disk accelerates backwards without bound (docs/model.md; "
                      "results carry a warning); needs eta_t = 0",
                      &make<LiteralFreezeSpring, true, false>},
};

}  // namespace

std::span<const NormalLawInfo> normalLaws() { return kNormalLaws; }
std::span<const TangentialLawInfo> tangentialLaws() { return kTangentialLaws; }

const NormalLawInfo& lawInfo(NormalLaw law) {
  for (const NormalLawInfo& row : kNormalLaws)
    if (row.law == law) return row;
  throw std::invalid_argument("scene.contact.normal: not a law of the table");
}

const TangentialLawInfo& lawInfo(TangentialLaw law) {
  for (const TangentialLawInfo& row : kTangentialLaws)
    if (row.law == law) return row;
  throw std::invalid_argument("scene.contact.tangential: not a law of the table");
}

const char* toString(NormalLaw law) { return lawInfo(law).name; }
const char* toString(TangentialLaw law) { return lawInfo(law).name; }

NormalLaw normalLawFromLegacy(bool normal_damping) {
  return normal_damping ? NormalLaw::SpringDashpot : NormalLaw::Spring;
}

TangentialLaw tangentialLawFromLegacy(FrictionLaw friction, int dimension, double eta_t) {
  switch (friction) {
    case FrictionLaw::None: return TangentialLaw::None;
    case FrictionLaw::LiteralFreeze: return TangentialLaw::LiteralFreeze;
    case FrictionLaw::ClippedSpring: break;
  }
  if (dimension == 3) return TangentialLaw::ProjectedSpringDashpot;
  return eta_t > 0 ? TangentialLaw::ClippedSpringDashpot : TangentialLaw::ClippedSpring;
}

std::unique_ptr<ContactForces> makeContactForces(const SceneConfig& s, double dt,
                                                 ContactLanes lanes) {
  const bool avx = lanes == ContactLanes::Widest && __builtin_cpu_supports("avx");
  return lawInfo(s.contact.tangential).make(s, dt, avx);
}

}  // namespace sandpile
