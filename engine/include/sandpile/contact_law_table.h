// The one registration table of the contact laws (LAMMPS GRANULAR-style slots, each with a
// `none` choice where the physics allows one): per law its keyword, the dimensions it
// supports, which parameters it reads and their extra constraints, what calibration sees of it,
// its schema text, its fingerprint code and its type. Each row of either slot carries its law's
// type (contact_law_table.cpp), and makeContactForces instantiates the kernels for the pair of
// rows a scene names: a law of either slot composes with every law of the other. The names the
// job spec accepts, validate()'s law checks, the dt guard's modes, the fingerprint and the
// kernels all come from here; tests/contact_law_test.cpp checks that api/job-spec.schema.json
// lists exactly these names.
//
// Adding a law (docs/architecture.md, "Add a contact law"): its value in NormalLaw or
// TangentialLaw (config.h), its type in contact_law.h (a 3D tangential law gives trial() and
// limit(); the kernels stage its own Trial<T>), one typed row in contact_law_table.cpp, its
// name in the schema's enum and its text in the schema's description, and a closed-form test.
#pragma once

#include <cstdint>
#include <memory>
#include <span>
#include <string>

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
  // The fingerprint's code (one byte): the old effects.normal_damping value of the laws it
  // names (so every stored job and pile keeps its fingerprint), a new value for a new law.
  std::uint8_t fingerprint_code;
  const char* description;  // the schema's text of the keyword (lawListText)
};

struct TangentialLawInfo {
  TangentialLaw law;
  const char* name;     // scene.contact.tangential
  bool in_2d, in_3d;    // the dimensions it supports (its row's; the kernels of no other are built)
  bool spring;          // reads k_t and mu; a tangential spring mode for the dt guard
  EtaTUse eta_t;
  bool hazard;          // a documented hazard: the results carry a warning, never a default
  // The fingerprint's code: the old FrictionLaw value of the laws the old fields name (so
  // every stored job and pile keeps its fingerprint), a new value for a new law.
  std::int32_t fingerprint_code;
  const char* description;  // the schema's text of the keyword (lawListText)
  // Its history is integrated by AB2 from the previous step's slip (readsPreviousSlip of its
  // type, set by its row): it needs run.integrator ab2, and the dt guard analyses it so.
  bool previous_slip = false;
};

std::span<const NormalLawInfo> normalLaws();
std::span<const TangentialLawInfo> tangentialLaws();
const NormalLawInfo& lawInfo(NormalLaw law);
const TangentialLawInfo& lawInfo(TangentialLaw law);

// The laws of a slot as the schema's description lists them: "name: description", in the
// table's order, joined by "; " (tests/contact_law_test.cpp holds the schema to it).
std::string lawListText(std::span<const NormalLawInfo> rows);
std::string lawListText(std::span<const TangentialLawInfo> rows);

// The laws the old fields name (docs/model.md "Contact laws by keyword"), explicit so that no
// old spec changes meaning: normal_damping true -> spring_dashpot, false -> spring; friction
// none -> none, literal_freeze -> literal_freeze, clipped_spring -> in 3D
// projected_spring_dashpot, in 2D clipped_spring_dashpot when eta_t > 0, else clipped_spring.
NormalLaw normalLawFromLegacy(bool normal_damping);
TangentialLaw tangentialLawFromLegacy(FrictionLaw friction, int dimension, double eta_t);

}  // namespace sandpile
