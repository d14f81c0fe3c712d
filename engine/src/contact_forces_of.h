// The contact stage of one composed ContactModel: runs the scene's kernels (pair_kernel_2d.h,
// wall_kernel_2d.h, pair_kernel_3d.h, plate_kernel_3d.h, contact_candidates.h), with their
// scratch held here and handed to them explicitly. Instantiated by the law table's factories
// (contact_law_table.cpp) only.
#pragma once

#include <vector>

#include "contact_candidates.h"
#include "pair_kernel_2d.h"
#include "pair_kernel_3d.h"
#include "plate_kernel_3d.h"
#include "rows_3d.h"
#include "sandpile/contact_forces.h"
#include "sandpile/contact_law.h"
#include "wall_kernel_2d.h"

namespace sandpile {

// D = 2: disks in the xy plane, gravity along -y, the scene's walls. D = 3: spheres, gravity
// along -z, the plate (an immovable body filling z <= 0 under the disc of radius plate_radius
// around the z axis; its contact history is wall_history[0], present only with the plate).
template <int D, class Normal, class Tangential>
class ContactForcesOf final : public ContactForces {
 public:
  ContactForcesOf(ContactModel<Normal, Tangential> model, bool gravity, bool avx,
                  double plate_radius = 0)
      : model_(model), gravity_(gravity), avx_(avx), plate_radius_(plate_radius) {}

  int historyWidth() const override { return Tangential::history_width; }

  void compute(Particles& p, NeighbourList& list, const std::vector<Wall>& walls,
               WallHistory& wall_history) override {
    constexpr int hw = Tangential::history_width;
    if constexpr (D == 3) {
      kernels3d::Workspace& ws = workspace3_;
      if (candidatesStale<3>(ws.candidates, p, list)) selectCandidates<3, hw>(ws.candidates, p, list);
      kernels3d::pack<Tangential::active>(p, ws, gravity_);  // the forces start in the rows
      kernels3d::pairForces(model_, list, ws, avx_);
      if (plate_radius_ > 0)  // a scene with the plate has its history (Simulation)
        kernels3d::plateForces(model_, p, plate_radius_, wall_history.at(0), ws, avx_);
      kernels3d::unpack<Tangential::active>(p, ws);
    } else {
      kernels2d::resetForces<Tangential>(p, gravity_);
      if (candidatesStale<2>(candidates2_, p, list)) selectCandidates<2, hw>(candidates2_, p, list);
      kernels2d::pairForces(model_, p, list, candidates2_, avx_);
      for (std::size_t w = 0; w < walls.size(); ++w)
        kernels2d::wallForces(model_, p, walls[w], wall_history[w]);
    }
  }

 private:
  ContactModel<Normal, Tangential> model_;
  bool gravity_;
  bool avx_;             // four lanes where the CPU has AVX: the same bits, sooner
  double plate_radius_;  // 3D: the plate's radius, 0 without a plate
  // The kernels' scratch (derived state, never checkpointed): 2D needs only its candidates.
  ContactCandidates candidates2_;
  kernels3d::Workspace workspace3_;
};

}  // namespace sandpile
