// The pile cache (initial_pile.h): one file per pile fingerprint, read as hostile input.
//
// Format 2 (since issue 16):  u32 "PIL2", u64 key, u64 payload length, u64 FNV-1a of the
//   payload; payload = particles, neighbour list, u8 record flag, and for "fed" the record
//   (u32 "PREC", u32 version 1, then its fields in PilePreparationRecord's order).
// Format 1 (before):          u32 "PILE", u64 key, particles, neighbour list. Read for
//   "lattice" only (it has no record), never written.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <new>

#include "sandpile/byte_stream.h"
#include "sandpile/cost_model.h"
#include "sandpile/fingerprint.h"
#include "sandpile/initial_pile.h"

namespace sandpile {
namespace {

constexpr std::uint32_t kPileMagicV1 = 0x454c4950;  // "PILE"
constexpr std::uint32_t kPileMagicV2 = 0x324c4950;  // "PIL2"
constexpr std::uint32_t kRecordTag = 0x43455250;    // "PREC"
constexpr std::uint32_t kRecordVersion = 1;

void putRecord(ByteWriter& w, const PilePreparationRecord& r) {
  w.put(kRecordTag);
  w.put(kRecordVersion);
  w.put(r.seed);
  w.put(r.lattice.count);
  w.put(r.lattice.slope);
  w.putVector(r.windows);
  w.put(r.converged_at);
  w.put(r.fed);
  w.put(r.removed);
  w.put(r.prepared.count);
  w.put(r.prepared.slope);
}

PilePreparationRecord getRecord(ByteReader& r) {
  if (r.get<std::uint32_t>() != kRecordTag || r.get<std::uint32_t>() != kRecordVersion)
    throw std::runtime_error("no preparation record of version 1");
  PilePreparationRecord out;
  out.seed = r.get<std::uint64_t>();
  out.lattice.count = r.get<double>();
  out.lattice.slope = r.get<double>();
  r.getVector(out.windows);
  out.converged_at = r.get<double>();
  out.fed = r.get<std::uint64_t>();
  out.removed = r.get<std::uint64_t>();
  out.prepared.count = r.get<double>();
  out.prepared.slope = r.get<double>();
  return out;
}

// What the engine relies on in a pile it did not build: the table this config's, every value
// finite, the grains' radii in range, every neighbour index in range. "" when it is sound.
std::string stateProblem(const JobConfig& config, SimulationState& s) {
  Particles& p = s.particles;
  const SceneConfig& scene = config.scene;
  if (p.dimension != scene.dimension) return "its dimension is not the scene's";
  const Particles table = makeTable(scene);
  if (p.fixed != table.size() || p.size() < p.fixed) return "its table is not the scene's";
  for (std::size_t i = 0; i < p.fixed; ++i)
    if (p.x[i] != table.x[i] || p.y[i] != table.y[i] || p.radius[i] != table.radius[i] ||
        (p.dimension == 3 && p.z[i] != table.z[i]))
      return "its table is not the scene's";
  bool finite = true;
  p.forEachArrayWithLevel([&](std::vector<double>& a, IntegratorHistory) {
    for (double v : a) finite = finite && std::isfinite(v);
  });
  if (!finite) return "it holds a value that is not finite";
  for (std::size_t i = p.fixed; i < p.size(); ++i)
    if (!(p.radius[i] >= scene.radius_min && p.radius[i] <= scene.radius_max && p.mass[i] > 0 &&
          p.inv_mass[i] > 0 && p.inv_inertia[i] >= 0))
      return "particle " + std::to_string(i) + " has a radius or mass out of range";
  const NeighbourList& list = s.neighbours;
  const std::size_t n = p.size();
  const Pair* previous = nullptr;
  for (const Pair& q : list.pairs()) {
    if (!(q.i < q.j && q.j < n)) return "a neighbour pair names a particle out of range";
    if (previous && !(previous->i < q.i || (previous->i == q.i && previous->j < q.j)))
      return "the neighbour pairs are not sorted";
    previous = &q;
  }
  // (A history width that is not the contact law's makes the simulation start a fresh list.)
  if (!list.needsRebuild(p)) {
    if (list.first().size() != n + 1) return "the neighbour index does not match the particles";
    std::uint32_t before = 0;
    for (std::uint32_t f : list.first()) {
      if (f > list.pairs().size() || f < before) return "the neighbour index points out of the pairs";
      before = f;
    }
  }
  return "";
}

// The largest file a pile of this config can make: 1 KiB per particle there can be (a
// particle is about 300 bytes with its pairs) and 1 MiB more.
std::uintmax_t maxFileBytes(const JobConfig& c) {
  const PileConfig& p = c.scene.pile;
  const double fed = p.preparation == PilePreparation::Fed ? p.feed_max_time / preparationFeedInterval(c.scene) + 1 : 0.0;
  const double particles = static_cast<double>(initialPileSites(c) + tableParticles(c.scene)) + fed;
  return static_cast<std::uintmax_t>(std::min(1024.0 * particles + 1048576.0, 1e12));
}

// The pile in `bytes`, or nullopt with `why`.
std::optional<PileLoad> parse(const JobConfig& config, std::uint64_t key, const std::vector<std::uint8_t>& bytes,
                              std::string& why) {
  const bool fed = config.scene.pile.preparation == PilePreparation::Fed;
  try {
    ByteReader head(bytes);
    const auto magic = head.get<std::uint32_t>();
    if (magic != kPileMagicV1 && magic != kPileMagicV2) {
      why = "not a pile cache file (bad magic number)";
      return std::nullopt;
    }
    if (head.get<std::uint64_t>() != key) {
      why = "the file's key is not this pile's";
      return std::nullopt;
    }
    std::vector<std::uint8_t> payload;
    if (magic == kPileMagicV1) {
      if (fed) {
        why = "a format-1 file has no preparation record";
        return std::nullopt;
      }
      payload.assign(bytes.begin() + 12, bytes.end());
    } else {
      const auto length = head.get<std::uint64_t>();
      const auto checksum = head.get<std::uint64_t>();
      if (length != bytes.size() - 28) {
        why = "the file says " + std::to_string(length) + " bytes, holds " + std::to_string(bytes.size() - 28);
        return std::nullopt;
      }
      if (fnv1a(bytes.data() + 28, length) != checksum) {
        why = "checksum mismatch (damaged bytes)";
        return std::nullopt;
      }
      payload.assign(bytes.begin() + 28, bytes.end());
    }
    ByteReader r(payload);
    PileLoad out;
    out.state.particles.deserialize(r);
    out.state.neighbours.deserialize(r);
    if (magic == kPileMagicV2) {
      const auto hasRecord = r.get<std::uint8_t>();
      if (hasRecord > 1 || (hasRecord == 1) != fed) {
        why = "its preparation record does not match scene.pile.preparation";
        return std::nullopt;
      }
      if (hasRecord) out.record = getRecord(r);
    }
    if (!r.atEnd()) {
      why = "bytes after the pile";
      return std::nullopt;
    }
    why = stateProblem(config, out.state);
    if (why.empty() && out.record) {
      why = recordProblem(config, *out.record, out.state.particles.size());
      if (!why.empty()) why = "its preparation record is not this config's: " + why;
    }
    if (!why.empty()) return std::nullopt;
    return out;
  } catch (const std::bad_alloc&) {
    why = "it asks for more memory than there is";
  } catch (const std::exception& e) {
    why = std::string("it cannot be read: ") + e.what();
  }
  return std::nullopt;
}

}  // namespace

std::string PileCache::pathFor(const JobConfig& config) const {
  char name[64];
  std::snprintf(name, sizeof name, "pile-%016llx.bin",
                static_cast<unsigned long long>(pileFingerprint(config)));
  return (std::filesystem::path(dir_) / name).string();
}

std::optional<PileLoad> PileCache::read(const JobConfig& config, std::string* why) const {
  std::string reason;
  std::optional<PileLoad> out;
  if (!dir_.empty()) {
    const std::string path = pathFor(config);
    std::error_code ec;
    const std::uintmax_t size = std::filesystem::file_size(path, ec);
    if (ec) {
      // No file (or no readable one): nothing refused.
    } else if (size > maxFileBytes(config)) {
      reason = "the file is larger (" + std::to_string(size) + " bytes) than a pile of this config can be";
    } else if (std::ifstream in{path, std::ios::binary}) {
      const std::vector<std::uint8_t> bytes((std::istreambuf_iterator<char>(in)), {});
      out = parse(config, pileFingerprint(config), bytes, reason);
    }
  }
  if (why) *why = reason;
  return out;
}

PileLoad PileCache::load(const JobConfig& config, const CancelToken* cancel) const {
  std::string rejected;
  if (std::optional<PileLoad> cached = read(config, &rejected)) return std::move(*cached);
  PreparedPile pile = preparePile(config, cancel);
  PileLoad out{std::move(pile.state), std::move(pile.record), true, std::move(rejected)};
  if (dir_.empty()) return out;

  ByteWriter payload;
  out.state.particles.serialize(payload);
  out.state.neighbours.serialize(payload);
  payload.put<std::uint8_t>(out.record ? 1 : 0);
  if (out.record) putRecord(payload, *out.record);
  ByteWriter w;
  w.put(kPileMagicV2);
  w.put(pileFingerprint(config));
  w.put<std::uint64_t>(payload.bytes().size());
  w.put<std::uint64_t>(fnv1a(payload.bytes().data(), payload.bytes().size()));
  const std::string path = pathFor(config);
  std::error_code ec;
  std::filesystem::create_directories(dir_, ec);
  // Another process may build the same pile (sweep children of one pile seed, SLURM tasks on
  // a shared folder): its own temporary name, then an atomic rename of identical bytes.
  const auto unique = static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
  const std::string tmp = path + ".tmp" + std::to_string(std::hash<std::string>{}(path) ^
                                                         reinterpret_cast<std::uintptr_t>(&w) ^ (unique * 0x9e3779b97f4a7c15ULL));
  {
    std::ofstream file(tmp, std::ios::binary);
    file.write(reinterpret_cast<const char*>(w.bytes().data()), static_cast<std::streamsize>(w.bytes().size()));
    file.write(reinterpret_cast<const char*>(payload.bytes().data()),
               static_cast<std::streamsize>(payload.bytes().size()));
    // Closed here, not by the destructor, so that a failure of the last buffered write (a full
    // disk takes the first bytes and refuses the rest) is seen and no cut file is renamed in.
    file.close();
    if (!file) {  // an unwritable cache only costs the rebuild next time
      std::filesystem::remove(tmp, ec);
      return out;
    }
  }
  std::filesystem::rename(tmp, path, ec);
  if (ec) std::filesystem::remove(tmp, ec);
  return out;
}

SimulationState PileCache::get(const JobConfig& config, bool* built, const CancelToken* cancel) const {
  PileLoad pile = load(config, cancel);
  if (built) *built = pile.built;
  return std::move(pile.state);
}

}  // namespace sandpile
