// sandpile-sweep: hands a sweep of executor "external" to a batch system and brings its
// results back into the store (docs/sweeps.md). The server keeps the sweep's children; this
// program runs beside it, on the machine that holds the SQLite file.
//
//   sandpile-sweep export --db DB --sweep ID --dir DIR [--run PATH] [--partition P]
//                         [--time HH:MM:SS] [--max-running N] [--mem M]
//     writes DIR/specs/NNNNN.json (one per child), DIR/children.tsv and DIR/sweep.sbatch, a
//     SLURM job array with one task per child running sandpile-run into DIR/results/NNNNN
//     (DIR must be on a filesystem every node sees). Marks the children running.
//   sandpile-sweep import --db DB --dir DIR
//     stores every finished task's outputs in its child job (series bit for bit; the spectrum
//     recomputed from it as the server does); a failed task fails its job with the end of its
//     log. Tasks not finished yet are left; run import again. Prints what it did.
//
// Exit codes: 0 done, 1 an error (the message says which), 2 usage.
#include <unistd.h>

#include <climits>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "analysis_output.h"
#include "job_results.h"
#include "job_store.h"
#include "jobspec.h"
#include "sandpile/job_pipeline.h"

using namespace sandpile;
namespace fs = std::filesystem;

namespace {

int usage(const std::string& why = "") {
  if (!why.empty()) std::cerr << "sandpile-sweep: " << why << "\n";
  std::cerr << "usage: sandpile-sweep export --db DB --sweep ID --dir DIR [--run PATH] [--partition P]\n"
               "                             [--time HH:MM:SS] [--max-running N] [--mem M]\n"
               "       sandpile-sweep import --db DB --dir DIR\n";
  return 2;
}

std::string slurp(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

std::string childName(std::size_t index) {
  char name[24];  // 20 digits at most
  std::snprintf(name, sizeof name, "%05zu", index);
  return name;
}

// The sandpile-run beside this program.
fs::path defaultRun() {
  char self[PATH_MAX];
  const ssize_t n = readlink("/proc/self/exe", self, sizeof self - 1);
  if (n <= 0) return "sandpile-run";
  self[n] = '\0';
  return fs::path(self).parent_path() / "sandpile-run";
}

std::string shellQuote(const std::string& text) {
  std::string quoted = "'";
  for (char c : text) quoted += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return quoted + "'";
}

int exportSweep(JobStore& store, const std::string& id, const fs::path& dir, const fs::path& run,
                const std::string& partition, const std::string& time, int maxRunning,
                const std::string& mem) {
  const auto sweep = store.sweep(id);
  if (!sweep) {
    std::cerr << "sandpile-sweep: no sweep " << id << " in the store\n";
    return 1;
  }
  if (sweep->executor != "external") {
    std::cerr << "sandpile-sweep: sweep " << id << " has executor \"" << sweep->executor
              << "\": the server's own workers run it; submit with \"executor\": \"external\" to export\n";
    return 1;
  }
  const std::vector<JobRecord> children = store.sweepJobs(id);
  fs::create_directories(dir / "specs");
  fs::create_directories(dir / "results");
  fs::create_directories(dir / "logs");
  fs::create_directories(dir / "piles");
  const fs::path abs = fs::absolute(dir);
  std::ofstream tsv(dir / "children.tsv");
  tsv << "# sweep " << id << "\n# index\tjob\tpoint\treplica\n";
  std::size_t exported = 0;
  for (std::size_t i = 0; i < children.size(); ++i) {
    const JobRecord& job = children[i];
    std::ofstream(dir / "specs" / (childName(i) + ".json")) << job.spec_json << "\n";
    tsv << i << "\t" << job.id << "\t" << job.sweep_point << "\t" << job.sweep_replica << "\n";
    if (!isFinal(job.status) &&
        store.setStatus(job.id, JobStatus::Running, "exported for SLURM to " + abs.string()))
      ++exported;
  }
  tsv.close();
  const std::string A = shellQuote(abs.string());
  std::ofstream sb(dir / "sweep.sbatch");
  sb << "#!/bin/bash\n"
     << "# One array task per child job of sweep " << id << " (written by sandpile-sweep export).\n"
     << "# Submit: sbatch " << (abs / "sweep.sbatch").string() << "   then: sandpile-sweep import --dir "
     << abs.string() << "\n"
     << "#SBATCH --job-name=sandpile-" << id.substr(0, 8) << "\n"
     << "#SBATCH --array=0-" << (children.empty() ? 0 : children.size() - 1)
     << (maxRunning > 0 ? "%" + std::to_string(maxRunning) : "") << "\n"
     << "#SBATCH --ntasks=1\n#SBATCH --cpus-per-task=1\n"
     << "#SBATCH --output=" << (abs / "logs" / "%a.log").string() << "\n";
  if (!partition.empty()) sb << "#SBATCH --partition=" << partition << "\n";
  if (!time.empty()) sb << "#SBATCH --time=" << time << "\n";
  if (!mem.empty()) sb << "#SBATCH --mem=" << mem << "\n";
  sb << "set -u\n"
     << "D=" << A << "\n"
     << "i=$(printf %05d \"$SLURM_ARRAY_TASK_ID\")\n"
     << "out=\"$D/results/$i\"\n"
     << "# Results appear whole: written into $out.partial, renamed when the run succeeded.\n"
     << "rm -rf \"$out.partial\" \"$out.failed\"\n"
     << "mkdir -p \"$out.partial\"\n"
     << shellQuote(run.string()) << " \"$D/specs/$i.json\" --out \"$out.partial\" --pile-cache \"$D/piles\" --quiet\n"
     << "rc=$?\n"
     << "if [ $rc -eq 0 ]; then rm -rf \"$out\"; mv \"$out.partial\" \"$out\"; else\n"
     << "  echo $rc > \"$out.partial/exit_code\"; mv \"$out.partial\" \"$out.failed\"; fi\n"
     << "exit $rc\n";
  sb.close();
  fs::permissions(dir / "sweep.sbatch", fs::perms::owner_all | fs::perms::group_read | fs::perms::others_read);
  std::cout << "exported " << children.size() << " children of sweep " << id << " to " << abs.string()
            << " (" << exported << " marked running)\nsubmit: sbatch " << (abs / "sweep.sbatch").string()
            << "\n";
  return 0;
}

int importSweep(JobStore& store, const fs::path& dir) {
  std::ifstream tsv(dir / "children.tsv");
  if (!tsv) {
    std::cerr << "sandpile-sweep: no " << (dir / "children.tsv").string() << " (run export first)\n";
    return 1;
  }
  int imported = 0, failed = 0, pending = 0, already = 0;
  std::string line;
  while (std::getline(tsv, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream fields(line);
    std::size_t index = 0;
    std::string id;
    fields >> index >> id;
    const auto job = store.job(id);
    if (!job) {
      std::cerr << "sandpile-sweep: job " << id << " (child " << index << ") is not in this store\n";
      return 1;
    }
    if (isFinal(job->status)) {
      ++already;
      continue;
    }
    const fs::path ok = dir / "results" / childName(index);
    const fs::path bad = dir / "results" / (childName(index) + ".failed");
    if (fs::exists(ok / "results.json") && fs::exists(ok / "series.csv")) {
      std::ifstream csv(ok / "series.csv");
      JobOutputs outputs;
      outputs.series = readSeriesCsv(csv);
      outputs.results_json = slurp(ok / "results.json");
      // The analysis stage of the job pipeline, as the server's runner does it.
      const JobConfig config = parseJobSpec(job->spec_json).config;
      const SpectrumOutputs spectrum = spectrumOutputs(analyseJob(config, outputs.series, JobHooks{}));
      outputs.spectrum_csv = spectrum.csv;
      outputs.spectrum_json = spectrum.json;
      store.setStatus(id, JobStatus::Running, "importing the results of SLURM task " + std::to_string(index));
      if (store.finishJob(id, outputs, "finished on SLURM (task " + std::to_string(index) + "), imported"))
        ++imported;
    } else if (fs::exists(bad)) {
      std::string log = slurp(dir / "logs" / (std::to_string(index) + ".log"));
      if (log.size() > 400) log = "..." + log.substr(log.size() - 400);
      const std::string code = slurp(bad / "exit_code");
      store.setStatus(id, JobStatus::Running, "importing the failure of SLURM task " + std::to_string(index));
      store.setStatus(id, JobStatus::Failed,
                      "SLURM task " + std::to_string(index) + " exited with " +
                          (code.empty() ? "?" : code.substr(0, code.find('\n'))) + ": " + log);
      ++failed;
    } else {
      ++pending;
    }
  }
  std::cout << "imported " << imported << ", failed " << failed << ", pending " << pending
            << ", already final " << already << "\n";
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) return usage();
  const std::string command = argv[1];
  std::string db, sweep, dir, partition, time, mem;
  fs::path run = defaultRun();
  int maxRunning = 0;
  for (int i = 2; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) return usage("missing value after " + a);
    const std::string v = argv[++i];
    if (a == "--db") db = v;
    else if (a == "--sweep") sweep = v;
    else if (a == "--dir") dir = v;
    else if (a == "--run") run = v;
    else if (a == "--partition") partition = v;
    else if (a == "--time") time = v;
    else if (a == "--mem") mem = v;
    else if (a == "--max-running") {
      try {
        maxRunning = std::stoi(v);
      } catch (const std::exception&) {
        return usage("--max-running takes a number, not " + v);
      }
    } else return usage("unknown option " + a);
  }
  if (db.empty() || dir.empty()) return usage("--db and --dir are required");
  try {
    JobStore store(db);
    if (command == "export") {
      if (sweep.empty()) return usage("export needs --sweep ID");
      return exportSweep(store, sweep, dir, run, partition, time, maxRunning, mem);
    }
    if (command == "import") return importSweep(store, dir);
    return usage("unknown command " + command);
  } catch (const std::exception& e) {
    std::cerr << "sandpile-sweep: " << e.what() << "\n";
    return 1;
  }
}
