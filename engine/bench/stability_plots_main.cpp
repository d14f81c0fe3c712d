// sandpile-stability-plots: the curves of docs/stability.md, from the scenes the stability
// tests assert on (engine reference_cases, tests/stability_checks.h): the slip of a disk rolling
// with a small initial slip over 1e4 time units per integrator, and a disk sliding at 1 under
// the literal Θ-freeze hazard law against the clipped law. Prints the figures the doc quotes.
//
//   sandpile-stability-plots [--out DIR] [--duration T]
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include "sandpile/reference_cases.h"
#include "svg_plot.h"

using namespace sandpile;

namespace {

void write(const std::filesystem::path& path, const std::string& text) {
  std::ofstream(path) << text;
  std::printf("wrote %s\n", path.c_str());
}

}  // namespace

int main(int argc, char** argv) {
  std::string out = "docs";
  double duration = 1e4;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (a == "--out" && i + 1 < argc) out = argv[++i];
    else if (a == "--duration" && i + 1 < argc) duration = std::stod(argv[++i]);
    else {
      std::fprintf(stderr, "usage: sandpile-stability-plots [--out DIR] [--duration T]\n");
      return 2;
    }
  }
  std::filesystem::create_directories(out);
  const double slip = 0.005;  // tests/stability_checks.h kRollingSlip
  for (IntegratorKind kind : {IntegratorKind::AdamsBashforth2, IntegratorKind::VelocityVerlet,
                              IntegratorKind::SymplecticEuler, IntegratorKind::AdamsBashforth3}) {
    const JobConfig c = diskOnFloorConfig(kind, TangentialLaw::ClippedSpring, duration);
    Simulation sim(c, diskOnFloor(c, 1.0, -2.0 * (1.0 - slip)));
    const DiskTrace t = traceDisk(sim, 1.0);
    SeriesPlot p;
    p.name = "log10 max |v + r omega| per time unit";
    p.title = std::string("Rolling disk, initial slip 0.005: ") + toString(kind) + ", dt = 1e-3";
    for (std::size_t k = 0; k < t.t.size(); ++k) {
      p.t.push_back(t.t[k]);
      p.y.push_back(std::log10(std::max(t.slip[k], 1e-20)));
    }
    double lo = 1e300, hi = 0;
    for (std::size_t k = 1; k < t.slip.size(); ++k) {
      lo = std::min(lo, t.slip[k]);
      hi = std::max(hi, t.slip[k]);
    }
    std::printf("%s rolling: first window %.4g, later min %.4g max %.4g, last %.4g, vx end %.6f\n",
                toString(kind), t.slip.front(), lo, hi, t.slip.back(), t.vx.back());
    write(std::filesystem::path(out) / (std::string("stability-rolling-") + toString(kind) + ".svg"),
          seriesSvg(p));
  }
  for (TangentialLaw law : {TangentialLaw::LiteralFreeze, TangentialLaw::ClippedSpring}) {
    JobConfig c = diskOnFloorConfig(IntegratorKind::AdamsBashforth2, law, 200);
    c.run.max_kinetic_energy = 1e12;  // the watchdog would stop the runaway near t = 45
    Simulation sim(c, diskOnFloor(c, 1.0, 0.0));
    const DiskTrace t = traceDisk(sim, 0.1);
    SeriesPlot p;
    p.name = "vx";
    p.unit = "sqrt(g d)";
    p.title = std::string("Disk sliding at 1 on the floor, ab2: ") + toString(law);
    p.t = t.t;
    p.y = t.vx;
    std::printf("%s sliding: vx(10) = %.4g, vx(100) = %.4g, vx(200) = %.4g\n", toString(law),
                t.vx[99], t.vx[999], t.vx.back());
    write(std::filesystem::path(out) / (std::string("stability-sliding-") + toString(law) + ".svg"),
          seriesSvg(p));
  }
  return 0;
}
