// The jump over quiet time of the sleeping effect (sleeping.cpp; docs/model.md "Sleeping"):
// when nothing is awake but particles in free flight, the simulation jumps to the next step
// another effect runs at, moving them in closed form. This is the jump's geometry: how far it
// may go, and the flight itself from the state at its start (the anchor).
#pragma once

#include <cmath>
#include <cstdint>
#include <vector>

#include "sandpile/byte_stream.h"
#include "sandpile/config.h"
#include "sandpile/neighbour_list.h"
#include "sandpile/particles.h"

namespace sandpile {

inline double speed2(const Particles& p, std::size_t i) {
  double v2 = p.vx[i] * p.vx[i] + p.vy[i] * p.vy[i];
  if (p.dimension == 3) v2 += p.vz[i] * p.vz[i];
  return v2;
}
inline double distance(const Particles& p, std::size_t i, std::size_t j) {
  const double dx = p.x[j] - p.x[i], dy = p.y[j] - p.y[i];
  const double dz = p.dimension == 3 ? p.z[j] - p.z[i] : 0.0;
  return std::sqrt(dx * dx + dy * dy + dz * dz);
}

class FreeFlight {
 public:
  // A jump is considered only with at most this many particles awake (drops in flight).
  static constexpr std::size_t kMostInFlight = 16;
  static constexpr std::size_t kAnchorWidth = 6;  // x, y, z, vx, vy, vz per free particle

  FreeFlight(const JobConfig& c);

  // True when at most kMostInFlight particles are awake and none of them has a listed pair or
  // a wall or the plate within the margin (the jump then checks every gap itself).
  bool inFlightOnly(const Particles& p, const std::vector<Pair>& pairs) const;
  // The step a jump from `now` may go to, at most limit (0: none; limit when nothing is awake).
  std::uint64_t plan(const Particles& p, std::uint64_t now, std::uint64_t limit) const;
  // Records the free particles' state at the jump's start.
  void anchor(const Particles& p, std::uint64_t now);
  // Moves the free particles to their closed-form state at step `to` of the anchored jump.
  void fly(Particles& p, std::uint64_t to) const;

  // The anchor in a checkpoint (sleeping's section), and whether a loaded one fits a jump to
  // jumpTo (0: none under way) with `free` particles awake.
  void save(ByteWriter& w) const {
    w.put(anchor_step_);
    w.putVector(anchor_);
  }
  void load(ByteReader& r) {
    anchor_step_ = r.get<std::uint64_t>();
    r.getVector(anchor_);
  }
  bool fits(std::uint64_t jumpTo, std::size_t free) const {
    return jumpTo == 0 || (anchor_.size() == free * kAnchorWidth && anchor_step_ <= jumpTo);
  }

 private:
  // The smallest gap of particle i to any other particle, wall or the plate (brute force: the
  // neighbour list may not hold a drop spawned this step).
  double gapOf(const Particles& p, std::size_t i) const;

  double margin_, dt_, g_;
  std::vector<Wall> walls_;
  double plate_;  // 3D: the plate's radius; -1 without one
  std::uint64_t anchor_step_ = 0;
  std::vector<double> anchor_;
};

}  // namespace sandpile
