#include "sandpile/checkpoint.h"

#include <cstring>
#include <exception>
#include <new>

#include "sandpile/byte_stream.h"

namespace sandpile {
namespace {

constexpr std::uint32_t kEnvelopeMagic = 0x434a5053;  // "SPJC"
constexpr std::uint32_t kEnvelopeVersion = 1;
constexpr std::size_t kHeaderBytes = 4 + 4 + 8 + 8;  // magic, version, length, checksum

// What the kernels rely on beyond what the byte reader checks: every index in range and every
// per-particle array of the right length.
std::string inconsistency(const Simulation& sim) {
  const Particles& p = sim.particles();
  const NeighbourList& list = sim.neighbours();
  const std::size_t n = p.size();
  for (const Pair& q : list.pairs())
    if (q.i >= n || q.j >= n) return "a neighbour pair names a particle beyond the " + std::to_string(n);
  if (list.history().size() != list.pairs().size() * static_cast<std::size_t>(list.historyWidth()))
    return "the contact history does not match the neighbour pairs";
  // A list that will be used as it is (no rebuild due) indexes every particle's pairs.
  if (!list.needsRebuild(p)) {
    if (list.first().size() != n + 1) return "the neighbour index does not match the particles";
    for (std::uint32_t f : list.first())
      if (f > list.pairs().size()) return "the neighbour index points beyond the pairs";
  }
  const std::size_t width = p.dimension == 3 ? 3 : 1;
  for (const auto& h : sim.state().wall_history)
    if (h.size() != n * width) return "a wall history does not match the particles";
  return "";
}

}  // namespace

std::vector<std::uint8_t> sealCheckpoint(const Simulation& sim) {
  const std::vector<std::uint8_t> payload = sim.checkpoint();
  ByteWriter w;
  w.put(kEnvelopeMagic);
  w.put(kEnvelopeVersion);
  w.put<std::uint64_t>(payload.size());
  w.put<std::uint64_t>(fnv1a(payload.data(), payload.size()));
  std::vector<std::uint8_t> bytes = std::move(w.bytes());
  bytes.insert(bytes.end(), payload.begin(), payload.end());
  return bytes;
}

CheckpointLoad loadCheckpoint(const JobConfig& config, const std::vector<std::uint8_t>& bytes,
                              Series recorded) {
  CheckpointLoad out;
  if (bytes.size() < kHeaderBytes) {
    out.error = "checkpoint of " + std::to_string(bytes.size()) + " bytes is shorter than its header";
    return out;
  }
  std::uint32_t magic = 0, version = 0;
  std::uint64_t length = 0, checksum = 0;
  std::memcpy(&magic, bytes.data(), 4);
  std::memcpy(&version, bytes.data() + 4, 4);
  std::memcpy(&length, bytes.data() + 8, 8);
  std::memcpy(&checksum, bytes.data() + 16, 8);
  if (magic != kEnvelopeMagic) {
    out.error = "not a sandpile checkpoint (bad magic number)";
    return out;
  }
  if (version != kEnvelopeVersion) {
    out.error = "checkpoint envelope version " + std::to_string(version) + " is not " +
                std::to_string(kEnvelopeVersion);
    return out;
  }
  if (length != bytes.size() - kHeaderBytes) {
    out.error = "checkpoint says " + std::to_string(length) + " bytes of state, holds " +
                std::to_string(bytes.size() - kHeaderBytes) + " (truncated or extended)";
    return out;
  }
  if (fnv1a(bytes.data() + kHeaderBytes, length) != checksum) {
    out.error = "checkpoint checksum mismatch (damaged bytes)";
    return out;
  }
  try {
    const std::vector<std::uint8_t> payload(bytes.begin() + kHeaderBytes, bytes.end());
    Simulation sim = Simulation::fromCheckpoint(config, payload, std::move(recorded));
    if (std::string why = inconsistency(sim); !why.empty()) {
      out.error = "checkpoint is inconsistent: " + why;
      return out;
    }
    out.simulation.emplace(std::move(sim));
  } catch (const std::bad_alloc&) {
    out.error = "checkpoint asks for more memory than there is";
  } catch (const std::exception& e) {
    out.error = std::string("checkpoint cannot be read: ") + e.what();
  }
  return out;
}

}  // namespace sandpile
