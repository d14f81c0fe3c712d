// The one registration table of the contact laws (LAMMPS GRANULAR-style slots, each with a
// `none` choice where the physics allows one): per law its keyword, the dimensions it
// supports, which parameters it reads and their extra constraints, what calibration sees of it,
// its schema text and the factory that instantiates the contact kernels for it. The names the
// job spec accepts, validate()'s law checks, the dt guard's modes, the fingerprint and the
// kernels all come from here; tests/contact_law_test.cpp checks that api/job-spec.schema.json
// lists exactly these names.
//
// Adding a law (docs/architecture.md, "Add a contact law"): its value in NormalLaw or
// TangentialLaw (config.h), its type in contact_law.h (a 3D tangential law gives trial() and
// limit(); the kernels stage its own Trial<T>), one row in contact_law_table.cpp, its name in
// the schema's enum, and a closed-form test.
#pragma once

#include <cstdint>
#include <memory>
#include <span>

#include "sandpile/config.h"
#include "sandpile/contact_forces.h"

namespace sandpile {

// What a tangential law asks of scene.contact.eta_t (beyond validate()'s eta_t >= 0).
enum class EtaTUse {
  Ignored,   // not read (frictionless)
  Zero,      // a law without a tangential dashpot: eta_t must be 0
  Positive,  // a dashpot law whose eta_t = 0 form is another law: eta_t > 0
  Any,       // read, any eta_t >= 0
};

struct NormalLawInfo {
  NormalLaw law;
  const char* name;         // scene.contact.normal
  bool damped;              // reads eta_n (the dt guard's normal mode is damped by it)
  bool legacy_damping;      // effects.normal_damping that names it; the fingerprint's byte
  const char* description;  // the schema's text of the keyword
};

using ContactForcesFactory = std::unique_ptr<ContactForces> (*)(const SceneConfig& scene,
                                                                double dt, bool avx);

struct TangentialLawInfo {
  TangentialLaw law;
  const char* name;     // scene.contact.tangential
  bool in_2d, in_3d;    // the dimensions it supports
  bool spring;          // reads k_t and mu; a tangential spring mode for the dt guard
  EtaTUse eta_t;
  bool hazard;          // a documented hazard: the results carry a warning, never a default
  // The fingerprint's code: the old FrictionLaw value of the laws the old fields name (so
  // every stored job and pile keeps its fingerprint), a new value for a new law.
  std::int32_t fingerprint_code;
  const char* description;
  ContactForcesFactory make;  // instantiates the kernels for this law and the scene's normal law
};

std::span<const NormalLawInfo> normalLaws();
std::span<const TangentialLawInfo> tangentialLaws();
const NormalLawInfo& lawInfo(NormalLaw law);
const TangentialLawInfo& lawInfo(TangentialLaw law);

// The laws the old fields name (docs/model.md "Contact laws by keyword"), explicit so that no
// old spec changes meaning: normal_damping true -> spring_dashpot, false -> spring; friction
// none -> none, literal_freeze -> literal_freeze, clipped_spring -> in 3D
// projected_spring_dashpot, in 2D clipped_spring_dashpot when eta_t > 0, else clipped_spring.
NormalLaw normalLawFromLegacy(bool normal_damping);
TangentialLaw tangentialLawFromLegacy(FrictionLaw friction, int dimension, double eta_t);

}  // namespace sandpile
