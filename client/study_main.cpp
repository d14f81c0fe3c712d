// sandpile-study: the paper's study through the service, part by part, and its report
// (study.h; docs/reproduction.md).
#include <cstdlib>
#include <iostream>
#include <string>
#include <vector>

#include "study.h"

namespace {

constexpr const char* kUsage =
    "usage: sandpile-study run PART [PART ...] [--server URL] [--token T] [--parts DIR] [--out DIR]\n"
    "                          [--state DIR] [--poll S] [--label TEXT]\n"
    "       sandpile-study report [--out DIR] [--markdown FILE] [--sensitivity FILE] [--plots DIR]\n"
    "                             [--parts DIR]\n"
    "       sandpile-study plan [PART ...] [--server URL] [--token T] [--parts DIR] [--out DIR]\n"
    "\n"
    "run: submits each part (PARTS/PART.json, a sweep request with a title and what to fetch) to a\n"
    "running sandpile-server, or follows the sweep STATE/PART.sweep names when the server still has\n"
    "it, it was not dismissed and PART.json's sweep is the one it was submitted with (an edited part\n"
    "dismisses its old sweep and is submitted again), waits, and writes OUT/PART/ (results.csv,\n"
    "results.json, children.csv, meta.json, ...).\n"
    "A part with a successful OUT/PART/meta.json is skipped. Defaults: --server $SANDPILE_SERVER or\n"
    "http://127.0.0.1:8080, --token $SANDPILE_TOKEN, --parts docs/reproduction/parts,\n"
    "--out docs/reproduction, --state var/reproduction, --poll 10 [s].\n"
    "report: writes docs/reproduction.md (--markdown) and its figures (--plots, default the --out\n"
    "directory) from OUT/*/ alone, and lists the parts of --parts without results; and what each\n"
    "model reading does, from the ms-* parts (--sensitivity, default model-sensitivity.md beside\n"
    "--markdown).\n"
    "plan: for each part (every one of --parts by default) the server's estimate of its sweep (a dry\n"
    "run: nothing is stored) beside the core-hours it took when it ran, and what the parts still to\n"
    "run come to, scaled by how the parts done compared with their estimates.\n"
    "exit: 0 ok, 1 a part's sweep failed, 2 usage or a bad file, 3 server unreachable\n";

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> args(argv + 1, argv + argc);
  if (args.empty() || args[0] == "-h" || args[0] == "--help") {
    std::cout << kUsage;
    return args.empty() ? 2 : 0;
  }
  sandpile::study::RunOptions run;
  if (const char* s = std::getenv("SANDPILE_SERVER")) run.server = s;
  if (const char* t = std::getenv("SANDPILE_TOKEN")) run.token = t;
  sandpile::study::ReportOptions report;
  bool plotsSet = false;
  std::vector<std::string> names;
  for (std::size_t i = 1; i < args.size(); ++i) {
    const std::string& a = args[i];
    const bool hasValue = i + 1 < args.size();
    auto value = [&]() -> std::string { return args[++i]; };
    if (a.rfind("--", 0) == 0 && !hasValue) {
      std::cerr << "sandpile-study: " << a << " needs a value\n" << kUsage;
      return 2;
    }
    if (a == "--server") run.server = value();
    else if (a == "--token") run.token = value();
    else if (a == "--parts") run.parts_dir = report.parts_dir = value();
    else if (a == "--out") run.out_dir = report.out_dir = value();
    else if (a == "--state") run.state_dir = value();
    else if (a == "--label") run.label = value();
    else if (a == "--markdown") report.markdown = value();
    else if (a == "--sensitivity") report.sensitivity = value();
    else if (a == "--plots") report.plot_dir = value(), plotsSet = true;
    else if (a == "--poll") {
      const std::string v = value();
      char* end = nullptr;
      run.poll_seconds = std::strtod(v.c_str(), &end);
      if (end != v.c_str() + v.size() || !(run.poll_seconds >= 0.01 && run.poll_seconds <= 3600)) {
        std::cerr << "sandpile-study: --poll " << v << ": seconds in [0.01, 3600]\n";
        return 2;
      }
    } else if (a.rfind("--", 0) == 0) {
      std::cerr << "sandpile-study: unknown option " << a << "\n" << kUsage;
      return 2;
    } else {
      names.push_back(a);
    }
  }
  if (!plotsSet) report.plot_dir = report.out_dir;
  if (args[0] == "report") {
    if (!names.empty()) {
      std::cerr << "sandpile-study report: no parts are named (it reads every part under --out)\n";
      return 2;
    }
    return sandpile::study::writeReport(report, std::cout);
  }
  if (args[0] == "plan") return sandpile::study::planParts(names, run, std::cout);
  if (args[0] != "run" || names.empty()) {
    std::cerr << kUsage;
    return 2;
  }
  int worst = 0;
  for (const std::string& name : names) {
    const int rc = sandpile::study::runPart(name, run, std::cout);
    worst = std::max(worst, rc);
    if (rc >= 2) break;
  }
  return worst;
}
