#include "sandpile/initial_pile.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "sandpile/fingerprint.h"
#include "sandpile/rng.h"

namespace sandpile {
namespace {
constexpr std::uint32_t kPileMagic = 0x454c4950;  // "PILE"
}

Particles makeTable(const SceneConfig& scene) {
  Particles p;
  if (!scene.table) return p;
  const int n = static_cast<int>(std::floor(scene.table_width + 1e-9));
  for (int k = 0; k < n; ++k) p.addDisk(-0.5 * (n - 1) + k, 0.0, 0.5, true);
  return p;
}

SimulationState buildInitialPile(const JobConfig& config) {
  const SceneConfig& s = config.scene;
  SimulationState state;
  state.particles = makeTable(s);
  if (!s.initial_pile) return state;

  // Hex lattice inside the heap y - y0 <= slope (w/2 - 1 - |x|), bottom row clear of the table.
  Rng rng = makeRng(config.run.seed, RngStream::Pile);
  const double a = s.pile.lattice_spacing, rowHeight = a * std::sqrt(3.0) / 2;
  const double half = 0.5 * s.table_width - 1.0;
  const double y0 = 0.5 + 0.5 * a + 0.05;
  Particles& p = state.particles;
  for (int row = 0;; ++row) {
    const double y = y0 + row * rowHeight;
    const double reach = half - (y - y0) / s.pile.slope;
    if (reach < 0) break;
    const double offset = (row % 2) * 0.5 * a;
    const int k = static_cast<int>(std::floor((reach + offset) / a));
    for (int i = -k; i <= k; ++i) {
      const double x = i * a - offset;
      if (std::abs(x) > reach) continue;
      const double r = rng.uniform(s.radius_min, s.radius_max);
      const std::size_t id = p.addDisk(x, y, r, false);
      // A loose, kicked heap: never an exactly static start.
      p.vx[id] = rng.uniform(-0.05, 0.05);
      p.vy[id] = rng.uniform(-0.05, 0.05);
    }
  }

  JobConfig settle = config;
  settle.scene.effects.feeding = false;
  settle.observables = Observables{false, false, false, false, false};
  settle.run.transient = 0;
  settle.run.duration = s.pile.settle_time;
  Simulation sim(settle, std::move(state));
  sim.setTiming(false);
  sim.run(sim.totalSteps());
  return sim.state();
}

std::string PileCache::pathFor(const JobConfig& config) const {
  char name[64];
  std::snprintf(name, sizeof name, "pile-%016llx.bin",
                static_cast<unsigned long long>(pileFingerprint(config)));
  return (std::filesystem::path(dir_) / name).string();
}

SimulationState PileCache::get(const JobConfig& config, bool* built) const {
  if (built) *built = true;
  if (dir_.empty()) return buildInitialPile(config);
  const std::string path = pathFor(config);
  const std::uint64_t key = pileFingerprint(config);
  if (std::ifstream in{path, std::ios::binary}) {
    std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), {});
    try {
      ByteReader r(bytes);
      if (r.get<std::uint32_t>() == kPileMagic && r.get<std::uint64_t>() == key) {
        SimulationState state;
        state.particles.deserialize(r);
        state.neighbours.deserialize(r);
        if (r.atEnd()) {
          if (built) *built = false;
          return state;
        }
      }
    } catch (const std::exception&) {
      // A damaged snapshot is rebuilt below.
    }
  }
  SimulationState state = buildInitialPile(config);
  ByteWriter w;
  w.put(kPileMagic);
  w.put(key);
  state.particles.serialize(w);
  state.neighbours.serialize(w);
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  const std::string tmp = path + ".tmp" + std::to_string(std::hash<std::string>{}(path) ^ reinterpret_cast<std::uintptr_t>(&w));
  {
    std::ofstream out(tmp, std::ios::binary);
    out.write(reinterpret_cast<const char*>(w.bytes().data()),
              static_cast<std::streamsize>(w.bytes().size()));
    if (!out) return state;  // an unwritable cache only costs the rebuild next time
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) std::filesystem::remove(tmp, ec);
  return state;
}

}  // namespace sandpile
