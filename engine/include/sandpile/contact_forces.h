// The contact stage of a step: resets the forces (to gravity, if the scene has it) and adds
// the contact forces of every pair in the neighbour list and every particle-wall contact.
// Instantiated once per scene for its composed ContactModel.
#pragma once

#include <memory>
#include <vector>

#include "sandpile/config.h"
#include "sandpile/neighbour_list.h"
#include "sandpile/particles.h"

namespace sandpile {

// Contact history of particle-wall contacts: history[w][i] for wall w and particle i.
using WallHistory = std::vector<std::vector<double>>;

class ContactForces {
 public:
  virtual ~ContactForces() = default;
  // Not const: the kernels' scratch (candidates, packed rows, block columns) lives in the
  // object and is rewritten by every call; it is derived state, so checkpoints omit it.
  // wall_history: 2D, one entry per wall; 3D, the plate's (empty without a plate).
  virtual void compute(Particles& p, NeighbourList& list, const std::vector<Wall>& walls,
                       WallHistory& wall_history) = 0;
  // Values of contact history per contact (0 for frictionless models).
  virtual int historyWidth() const = 0;
};

// Lanes: the widest the CPU has (four with AVX, else two), or at most two. Both give the same
// bits (tested); the choice only exists so that a test can compare them.
enum class ContactLanes { Widest, AtMostTwo };

std::unique_ptr<ContactForces> makeContactForces(const SceneConfig& scene, double dt,
                                                 ContactLanes lanes = ContactLanes::Widest);

}  // namespace sandpile
