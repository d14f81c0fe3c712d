// The names of the configuration's enums (the job spec's keywords) and the accuracy presets'
// choices. The contact laws' names are their law-table rows (contact_law_table.cpp).
#include "sandpile/config.h"

namespace sandpile {

const char* toString(FrictionLaw law) {
  switch (law) {
    case FrictionLaw::None: return "none";
    case FrictionLaw::ClippedSpring: return "clipped_spring";
    case FrictionLaw::LiteralFreeze: return "literal_freeze";
  }
  return "invalid";
}

// Chosen from docs/accuracy-cost.md (sandpile-accuracy); docs/model.md lists each preset's
// measured cost and error. Paper must stay RunConfig's defaults: the golden hash rests on it.
PresetChoice presetChoice(AccuracyPreset preset) {
  switch (preset) {
    case AccuracyPreset::Fast: return {IntegratorKind::VelocityVerlet, 2e-3};
    case AccuracyPreset::Accurate: return {IntegratorKind::AdamsBashforth3, 2.5e-4};
    case AccuracyPreset::Paper:
    case AccuracyPreset::Custom: break;
  }
  return {IntegratorKind::AdamsBashforth2, 1e-3};
}

const char* toString(AccuracyPreset preset) {
  switch (preset) {
    case AccuracyPreset::Paper: return "paper";
    case AccuracyPreset::Fast: return "fast";
    case AccuracyPreset::Accurate: return "accurate";
    case AccuracyPreset::Custom: return "custom";
  }
  return "invalid";
}

const char* toString(IntegratorKind kind) {
  switch (kind) {
    case IntegratorKind::AdamsBashforth2: return "ab2";
    case IntegratorKind::VelocityVerlet: return "velocity_verlet";
    case IntegratorKind::AdamsBashforth3: return "ab3";
    case IntegratorKind::SymplecticEuler: return "symplectic_euler";
  }
  return "invalid";
}

const char* toString(Detrend detrend) {
  switch (detrend) {
    case Detrend::Mean: return "mean";
    case Detrend::Linear: return "linear";
  }
  return "invalid";
}

const char* toString(Window window) {
  switch (window) {
    case Window::None: return "none";
    case Window::Hann: return "hann";
  }
  return "invalid";
}

const char* toString(FitBinning binning) {
  switch (binning) {
    case FitBinning::None: return "none";
    case FitBinning::LogBins: return "log_bins";
  }
  return "invalid";
}

const char* toString(LifetimeSides sides) {
  switch (sides) {
    case LifetimeSides::EitherSide: return "either";
    case LifetimeSides::EachSide: return "each";
  }
  return "invalid";
}

const char* toString(FeedPosition position) {
  switch (position) {
    case FeedPosition::Centre: return "centre";
    case FeedPosition::Uniform: return "uniform";
    case FeedPosition::Excluded: return "excluded";
  }
  return "invalid";
}

const char* toString(KlrCounts counts) {
  switch (counts) {
    case KlrCounts::Pile: return "pile";
    case KlrCounts::All: return "all";
    case KlrCounts::Table: return "table";
  }
  return "invalid";
}

const char* toString(RestMeasure measure) {
  switch (measure) {
    case RestMeasure::Speed: return "speed";
    case RestMeasure::Slip: return "slip";
  }
  return "invalid";
}

const char* toString(KlrEnergy energy) {
  switch (energy) {
    case KlrEnergy::Total: return "total";
    case KlrEnergy::Translational: return "translational";
  }
  return "invalid";
}

const char* toString(PilePreparation preparation) {
  switch (preparation) {
    case PilePreparation::Lattice: return "lattice";
    case PilePreparation::Fed: return "fed";
  }
  return "invalid";
}

}  // namespace sandpile
