// The law table (contact_law_table.h) and the factories that compose a scene's ContactModel
// from its rows: the only place the kernels are instantiated.
#include "sandpile/contact_law_table.h"

#include <array>
#include <memory>
#include <stdexcept>
#include <string>
#include <tuple>
#include <type_traits>

#include "contact_forces_of.h"
#include "sandpile/contact_law.h"

namespace sandpile {
namespace {

// A row of the table: a law's description and its type. Tangential rows also fix the
// dimensions whose kernels are instantiated.
template <class Law>
struct NormalRow {
  using Type = Law;
  NormalLawInfo info;
};
template <class Law, bool In2D, bool In3D>
struct TangentialRow {
  using Type = Law;
  static constexpr bool in_2d = In2D, in_3d = In3D;
  TangentialLawInfo info;
};
template <class Law, bool In2D, bool In3D>
constexpr TangentialRow<Law, In2D, In3D> tangentialRow(TangentialLawInfo info) {
  info.in_2d = In2D;
  info.in_3d = In3D;
  info.previous_slip = readsPreviousSlip<Law>;
  return {info};
}

// ---- The table. One row per law; the order is the schema's.

constexpr std::tuple kNormalRows{
    NormalRow<LinearSpringDashpot>{{NormalLaw::SpringDashpot, "spring_dashpot", true, 1,
                                    "F_n = max(0, -k_n X - eta_n v_n), paper eq. (dem3)-(dem4): "
                                    "the spring and the normal dashpot, never attractive"}},
    NormalRow<LinearSpring>{{NormalLaw::Spring, "spring", false, 0,
                             "F_n = -k_n X: the spring alone, elastic (eta_n is not read)"}},
};

constexpr std::tuple kTangentialRows{
    tangentialRow<ClippedCoulombSpring, true, false>(
        {.law = TangentialLaw::ClippedSpring, .name = "clipped_spring", .spring = true,
         .eta_t = EtaTUse::Zero, .hazard = false, .fingerprint_code = 1,
         .description = "2D, the paper's law read as a clipped Coulomb spring: u_t integrates the "
                        "slip and |k_t u_t| <= mu |F_n| is enforced by clipping (physics notes 2); "
                        "needs eta_t = 0"}),
    tangentialRow<ClippedCoulombSpringDashpot, true, false>(
        {.law = TangentialLaw::ClippedSpringDashpot, .name = "clipped_spring_dashpot", .spring = true,
         .eta_t = EtaTUse::Positive, .hazard = false, .fingerprint_code = 1,
         .description = "2D, the clipped spring with a tangential dashpot: k_t u_t - eta_t v_t "
                        "clipped to mu |F_n|, u_t set to match (LAMMPS gran/hooke/history); needs "
                        "eta_t > 0"}),
    tangentialRow<ProjectedSpringDashpot, false, true>(
        {.law = TangentialLaw::ProjectedSpringDashpot, .name = "projected_spring_dashpot", .spring = true,
         .eta_t = EtaTUse::Any, .hazard = false, .fingerprint_code = 1,
         .description = "3D, the paper's law (section 6) as LAMMPS gran/hooke/history: the history "
                        "Psi kept in the tangent plane, k_t Psi - eta_t v_t capped at mu |F_n| and "
                        "Psi rescaled to the cap on slip"}),
    tangentialRow<ProjectedSpringDashpotUnbounded, false, true>(
        {.law = TangentialLaw::ProjectedSpringDashpotUnbounded, .name = "projected_spring_dashpot_unbounded",
         .spring = true, .eta_t = EtaTUse::Any, .hazard = false, .fingerprint_code = 3,
         .description = "3D, the paper's law as written (section 6: no limit on the shear in 3D): "
                        "as projected_spring_dashpot, but Psi is never rescaled, so it winds up "
                        "without bound during a slip while |F_t| stays at mu |F_n|"}),
    tangentialRow<Frictionless, true, true>(
        {.law = TangentialLaw::None, .name = "none", .spring = false, .eta_t = EtaTUse::Ignored,
         .hazard = false, .fingerprint_code = 0,
         .description = "frictionless: no tangential force and no rotation (k_t, eta_t, mu are not "
                        "read)"}),
    tangentialRow<LiteralFreezeSpring, true, false>(
        {.law = TangentialLaw::LiteralFreeze, .name = "literal_freeze", .spring = true,
         .eta_t = EtaTUse::Zero, .hazard = true, .fingerprint_code = 2,
         .description = "2D, a HAZARD for stability tests only, never for physics: the paper's "
                        "Theta rule read literally (u_t frozen at the cap, not clipped), under "
                        "which a sliding disk accelerates backwards without bound (docs/model.md; "
                        "results carry a warning); needs eta_t = 0"}),
    tangentialRow<ClippedCoulombSpringAB2, true, false>(
        {.law = TangentialLaw::ClippedSpringAB2, .name = "clipped_spring_ab2", .spring = true,
         .eta_t = EtaTUse::Zero, .hazard = false, .fingerprint_code = 6,
         .description = "2D, the clipped spring with u_t integrated by AB2 like the positions: the "
                        "force of a step is k_t u_t of that step clipped to mu |F_n|, then u_t += "
                        "-dt (3/2 v_t - 1/2 v_t of the previous step); needs run.integrator ab2 and "
                        "eta_t = 0"}),
    tangentialRow<SignAwareFreezeSpring, true, false>(
        {.law = TangentialLaw::SignAwareFreeze, .name = "sign_aware_freeze", .spring = true,
         .eta_t = EtaTUse::Zero, .hazard = false, .fingerprint_code = 4,
         .description = "2D, the paper's Theta rule read as a freeze that knows the slip's sign: u_t "
                        "integrates the slip while |k_t u_t| < mu |F_n| or while the slip unwinds "
                        "it, else stays frozen; never clipped (the first step of a slide overshoots "
                        "the cap); needs eta_t = 0"}),
    tangentialRow<UnclippedSpring, true, false>(
        {.law = TangentialLaw::UnclippedSpring, .name = "unclipped_spring", .spring = true,
         .eta_t = EtaTUse::Zero, .hazard = false, .fingerprint_code = 5,
         .description = "2D, the paper's Theta rule dropped: u_t integrates the slip every step and "
                        "F_t = k_t u_t with no Coulomb limit (mu is not read); needs eta_t = 0"}),
};

template <class Rows>
constexpr auto infosOf(const Rows& rows) {
  return std::apply([](const auto&... row) { return std::array{row.info...}; }, rows);
}
// Constant-initialised: other files may ask the table during their own static initialisation.
constexpr auto kNormalLaws = infosOf(kNormalRows);
constexpr auto kTangentialLaws = infosOf(kTangentialRows);

// The kernels of one pair of rows, in the dimensions the tangential row supports (only those
// are instantiated).
template <class NRow, class TRow>
std::unique_ptr<ContactForces> compose(const SceneConfig& s, double dt, bool avx) {
  using Normal = typename NRow::Type;
  using Tangential = typename TRow::Type;
  const ContactModel<Normal, Tangential> model{Normal::from(s.contact), Tangential::from(s.contact, dt)};
  const bool g = s.effects.gravity;
  if constexpr (TRow::in_3d) {
    if (s.dimension == 3) {
      const double plate = s.table ? 0.5 * s.table_width : 0.0;
      return std::make_unique<ContactForcesOf<3, Normal, Tangential>>(model, g, avx, plate);
    }
  }
  if constexpr (TRow::in_2d) {
    if (s.dimension == 2) return std::make_unique<ContactForcesOf<2, Normal, Tangential>>(model, g, avx);
  }
  throw std::invalid_argument(std::string("scene.contact.tangential \"") + lawInfo(s.contact.tangential).name +
                              "\" does not support dimension " + std::to_string(s.dimension));
}

// The scene's pair of rows: a fold over both slots' rows.
std::unique_ptr<ContactForces> composeScene(const SceneConfig& s, double dt, bool avx) {
  std::unique_ptr<ContactForces> out;
  std::apply(
      [&](const auto&... n) {
        const auto tryNormal = [&](const auto& nrow) {
          if (out || nrow.info.law != s.contact.normal) return;
          std::apply(
              [&](const auto&... t) {
                const auto tryTangential = [&](const auto& trow) {
                  if (out || trow.info.law != s.contact.tangential) return;
                  out = compose<std::decay_t<decltype(nrow)>, std::decay_t<decltype(trow)>>(s, dt, avx);
                };
                (tryTangential(t), ...);
              },
              kTangentialRows);
        };
        (tryNormal(n), ...);
      },
      kNormalRows);
  if (!out) throw std::invalid_argument("scene.contact: a law that is not in the table");
  return out;
}

template <class Info>
std::string listText(std::span<const Info> rows) {
  std::string out;
  for (const Info& row : rows) {
    if (!out.empty()) out += "; ";
    out += std::string(row.name) + ": " + row.description;
  }
  return out;
}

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

std::string lawListText(std::span<const NormalLawInfo> rows) { return listText(rows); }
std::string lawListText(std::span<const TangentialLawInfo> rows) { return listText(rows); }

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
  return composeScene(s, dt, avx);
}

}  // namespace sandpile
