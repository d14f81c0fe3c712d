// sandpile-study run: one part of the study through the service's API (study.h).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "http_client.h"
#include "job_cost.h"
#include "sandpile/avalanche.h"
#include "sandpile/byte_stream.h"
#include "study_parts.h"
#include "study_series.h"

namespace sandpile::study {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;
using client::HttpClient;
using client::HttpResponse;

struct Unreachable : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// How long a server may stay unreachable before the run gives up (it may be restarting).
constexpr double kUnreachableSeconds = 300.0;
// At most this many series files per part (rows kept per file: kMaxSeriesRows, study_series.h).
constexpr int kMaxSeriesChildren = 16;

void writeFile(const fs::path& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
  out.close();
  if (!out) throw std::runtime_error(path.string() + ": cannot write");
}

// GET with retries while the server is unreachable or overloaded (a restart, a 503).
HttpResponse getRetrying(HttpClient& http, const std::string& path) {
  const auto start = std::chrono::steady_clock::now();
  for (;;) {
    HttpResponse r = http.get(path);
    if (r.reached && r.status != 503 && r.status < 500) return r;
    const double waited = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (waited > kUnreachableSeconds)
      throw Unreachable("GET " + path + ": " + (r.reached ? "HTTP " + std::to_string(r.status) : r.error));
    std::this_thread::sleep_for(std::chrono::seconds(2));
  }
}

std::string getBody(HttpClient& http, const std::string& path) {
  HttpResponse r = getRetrying(http, path);
  if (r.status != 200) throw std::runtime_error("GET " + path + ": HTTP " + std::to_string(r.status) + ": " + r.body.substr(0, 500));
  return r.body;
}
json getJson(HttpClient& http, const std::string& path) { return json::parse(getBody(http, path)); }

std::string cell(const json& v) {
  if (v.is_null()) return "";
  if (v.is_string()) return csvField(v.get<std::string>());
  if (v.is_number_float()) {
    char b[40];
    std::snprintf(b, sizeof b, "%.17g", v.get<double>());
    return b;
  }
  if (v.is_boolean()) return v.get<bool>() ? "1" : "0";
  return csvField(v.dump());
}

// One row per child: its grid values, seed, what the analysis found and what the run cost.
const std::vector<std::pair<std::string, std::string>> kChildColumns = {
    {"seed", "spec.run.seed"},
    {"alpha", "alpha.value"}, {"alpha_stderr", "alpha.stderr"}, {"alpha_segments", "alpha.segments_fitted"},
    {"alpha_K", "alpha_K.value"}, {"alpha_phi", "alpha_phi.value"}, {"alpha_phi_stderr", "alpha_phi.stderr"},
    {"alpha_theta", "alpha_theta.value"}, {"alpha_theta_stderr", "alpha_theta.stderr"},
    {"T_a", "T_a.value"}, {"T_a_stderr", "T_a.stderr"}, {"T_a_runs", "T_a.count"},
    {"T_a_deflickered", "T_a_deflickered.value"}, {"f_w", "f_w.mean"},
    {"mode_left", "modes.left"}, {"mode_right", "modes.right"}, {"mode_competitive", "modes.competitive"},
    {"mode_window", "modes.window"}, {"mode_left_runs", "modes.durations.left.count"},
    {"mode_left_mean", "modes.durations.left.mean"}, {"mode_right_runs", "modes.durations.right.count"},
    {"mode_right_mean", "modes.durations.right.mean"},
    {"initial_particles", "initial_particles"}, {"particles", "particles"}, {"fed", "fed"}, {"removed", "removed"},
    {"sim_time", "sim_time"}, {"wall_seconds", "wall_seconds"}, {"run_seconds", "run_seconds"},
    {"particle_steps_per_second", "particle_steps_per_second"}, {"pile_built", "pile.built"},
    {"pile_seconds", "pile.seconds"}, {"steps", "steps"}, {"resumed_from_step", "resumed_from_step"},
    {"state_hash", "state_hash"}};


// Every child of the sweep, following the list's `next` links.
std::vector<json> listChildren(HttpClient& http, const std::string& sweep) {
  std::vector<json> children;
  std::string path = "/jobs?sweep=" + sweep + "&limit=100";
  for (int page = 0; page < 1000 && !path.empty(); ++page) {
    const json list = getJson(http, path);
    for (const json& j : list.at("jobs")) children.push_back(j);
    path.clear();
    for (const json& link : list.value("links", json::array()))
      if (link.value("rel", "") == "next") path = link.value("href", "");
  }
  return children;
}

// Writes the part's results into dir (absent before).
json collect(HttpClient& http, const json& part, const std::string& sweep,
             const fs::path& dir, std::ostream& log) {
  fs::create_directories(dir);
  writeFile(dir / "part.json", part.dump(2) + "\n");
  writeFile(dir / "results.csv", getBody(http, "/sweeps/" + sweep + "/results?format=csv"));
  writeFile(dir / "results.json", json::parse(getBody(http, "/sweeps/" + sweep + "/results?format=json")).dump(1) + "\n");

  std::vector<std::string> gridFields;
  for (const json& axis : part.at("sweep").at("grid")) gridFields.push_back(axis.at("field").get<std::string>());
  const json fetch = part.value("fetch", json::object());
  const bool modeMemory = fetch.value("mode_memory", false);
  const json series = fetch.value("series", json::object());
  const int seriesChildren = std::min(kMaxSeriesChildren, series.value("children", 0));
  const long every = std::max(1L, series.value("every", 1L));
  const std::vector<double> lengths = fwLengths(part);
  std::string fwLength;
  // fetch.k_l_summary: each child's k_l series reduced to its mean and its share of samples
  // above k_a, two columns of children.csv, where a series file per child would be too large
  // to commit (a series of 1e4 at 0.1 is 1e5 samples).
  const bool klSummary = fetch.value("k_l_summary", false);

  std::string children = "# one row per child job of the sweep; units as in results.json (docs/analysis.md)";
  if (klSummary) children += "; k_l_mean [m g d] the mean of the child's k_l series, k_l_active the share of its samples with k_l > k_a";
  children += "\njob,status";
  for (const std::string& f : gridFields) children += "," + f;
  for (const auto& [name, path] : kChildColumns) children += "," + name;
  if (klSummary) children += ",k_l_mean,k_l_active";
  children += "\n";
  std::string memory;
  double cpuSeconds = 0;
  int successful = 0, index = 0, estimated = 0, unknown = 0;
  for (const json& child : listChildren(http, sweep)) {
    const std::string id = child.at("jobID").get<std::string>(), childStatus = child.value("status", "");
    children += id + "," + childStatus;
    if (childStatus != "successful") {
      for (std::size_t k = 0; k < gridFields.size() + kChildColumns.size() + (klSummary ? 2 : 0); ++k) children += ",";
      children += "\n";
      ++index;
      continue;
    }
    ++successful;
    const json results = getJson(http, "/jobs/" + id + "/results");
    for (const std::string& f : gridFields) children.append(",").append(cell(atPath(results.at("spec"), f)));
    for (const auto& [name, path] : kChildColumns) children.append(",").append(cell(atPath(results, path)));
    if (klSummary) {
      const json k_a = atPath(results.at("spec"), "analysis.avalanche.k_a");
      const KlSummary k = klSummaryOf(getBody(http, "/jobs/" + id + "/series?channels=k_l"), k_a.is_number() ? k_a.get<double>() : 0.05);
      for (const double v : {k.mean, k.active}) children.append(",").append(std::isfinite(v) ? cell(json(v)) : "");
    }
    children += "\n";
    cpuSeconds += resultSeconds(results, estimated, unknown);  // protocol/job_cost.h
    if (modeMemory && !results.value("mode_memory", json()).is_null()) {
      std::istringstream table(getBody(http, "/jobs/" + id + "/mode-memory?format=csv"));
      std::string line;
      bool header = true;
      while (std::getline(table, line)) {
        if (line.empty() || line[0] == '#') continue;
        if (header) {
          if (memory.empty()) memory = "job," + line + "\n";
          header = false;
        } else {
          memory += id + "," + line + "\n";
        }
      }
    }
    if (!lengths.empty()) {
      std::string prefix = id;
      for (const std::string& f : gridFields) prefix.append(",").append(cell(atPath(results.at("spec"), f)));
      const std::string body = getBody(http, "/jobs/" + id + "/series?channels=" + client::encodeQueryValue("t,N_l,N_r"));
      try {
        fwLength += fwLengthRows(prefix, parseNlr(body), lengths);
      } catch (const std::exception& e) {
        throw std::runtime_error("fetch.f_w_lengths: GET /jobs/" + id + "/series: " + e.what());
      }
    }
    if (index < seriesChildren) {
      const std::string channels = series.value("channels", "");
      const std::string query = channels.empty() ? "" : "?channels=" + client::encodeQueryValue(channels);
      writeFile(dir / ("series-" + std::to_string(index) + ".csv"), thin(getBody(http, "/jobs/" + id + "/series" + query), every));
    }
    ++index;
  }
  writeFile(dir / "children.csv", children);
  if (!memory.empty()) writeFile(dir / "mode-memory.csv", memory);
  if (!lengths.empty()) {
    std::string header = "# f(w) again from windows of each length of every successful child's N_l and N_r series, as many "
                         "whole windows as it holds (windowedSizeFluctuation, sandpile/avalanche.h): f_w their mean, "
                         "f_w_sd their spread\n# units: length=sqrt(d/g) window=samples windows=1 f_w=particles "
                         "f_w_sd=particles\njob";
    for (const std::string& f : gridFields) header += "," + f;
    writeFile(dir / "f-w-length.csv", header + ",length,window,windows,f_w,f_w_sd\n" + fwLength);
  }
  log << "  " << successful << " of " << index << " children successful, " << cpuSeconds / 3600 << " core-hours\n";
  return {{"children", index}, {"successful", successful}, {"cpu_seconds", cpuSeconds},
          {"resumed_estimated", estimated}, {"resumed_last_attempt_only", unknown}};
}

// FNV-1a of the request's JSON text, in hex.
std::string requestHash(const json& request) {
  const std::string text = request.dump();
  char b[20];
  std::snprintf(b, sizeof b, "%016llx",
                static_cast<unsigned long long>(fnv1a(reinterpret_cast<const std::uint8_t*>(text.data()), text.size())));
  return b;
}

}  // namespace

int runPart(const std::string& name, const RunOptions& options, std::ostream& log) {
  json part;
  try {
    if (name.empty() || name.find_first_not_of("abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ0123456789-_") != std::string::npos)
      throw std::runtime_error("part name '" + name + "': letters, digits, - and _ only");
    part = json::parse(readBoundedFile(fs::path(options.parts_dir) / (name + ".json"), kMaxPartBytes));
    if (!part.is_object() || !part.contains("sweep") || !part["sweep"].is_object() || !part["sweep"].contains("grid"))
      throw std::runtime_error(name + ".json: no \"sweep\" object with a \"grid\"");
    try {
      fwLengths(part);  // a bad fetch.f_w_lengths is refused before the sweep runs
    } catch (const std::exception& e) {
      throw std::runtime_error(name + ".json: " + e.what());
    }
  } catch (const std::exception& e) {
    log << "sandpile-study: " << e.what() << "\n";
    return 2;
  }
  const fs::path dir = fs::path(options.out_dir) / name;
  if (fs::exists(dir / "meta.json")) {
    try {
      if (json::parse(readBoundedFile(dir / "meta.json", kMaxPartBytes)).value("status", "") == "successful") {
        log << name << ": done (" << (dir / "meta.json").string() << ")\n";
        return 0;
      }
    } catch (const std::exception&) {  // unreadable: run it again
    }
  }
  try {
    HttpClient http(options.server, options.token);
    // The state file: the sweep's ID, then the hash of the part's sweep request it was
    // submitted with (a file without the second line, from before, is followed as it is).
    const fs::path stateFile = fs::path(options.state_dir) / (name + ".sweep");
    const std::string request = requestHash(part["sweep"]);
    std::string sweep;
    if (fs::exists(stateFile)) {
      std::istringstream state(readBoundedFile(stateFile, 128));
      std::string submitted;
      std::getline(state, sweep);
      std::getline(state, submitted);
      for (std::string* line : {&sweep, &submitted})
        while (!line->empty() && std::isspace(static_cast<unsigned char>(line->back()))) line->pop_back();
      if (sweep.size() != 32 || sweep.find_first_not_of("0123456789abcdef") != std::string::npos) sweep.clear();
      const HttpResponse r = sweep.empty() ? HttpResponse{} : getRetrying(http, "/sweeps/" + sweep);
      if (sweep.empty()) {
      } else if (r.status != 200) {
        log << name << ": sweep " << sweep << " is not on this server; submitting again\n";
        sweep.clear();
      } else if (!submitted.empty() && submitted != request) {
        // The part was edited since: its old sweep is another request, whose results would
        // go out under the new part's title. Dismiss it so that it stops taking workers.
        log << name << ": " << name << ".json changed since sweep " << sweep
            << " was submitted; dismissing that sweep and submitting the part again\n";
        const HttpResponse d = http.del("/sweeps/" + sweep);
        if (!d.reached) throw Unreachable("DELETE /sweeps/" + sweep + ": " + d.error);
        if (d.status != 200 && d.status != 409) {  // 409: it had finished
          log << "sandpile-study: " << name << ": DELETE /sweeps/" << sweep << ": HTTP " << d.status << ": " << d.body
              << "\n";
          return 3;
        }
        sweep.clear();
      } else if (json::parse(r.body).value("status", "") == "dismissed") {
        log << name << ": sweep " << sweep << " was dismissed; submitting again\n";
        sweep.clear();
      }
    }
    if (sweep.empty()) {
      const HttpResponse r = http.post("/sweeps", part["sweep"].dump(), "application/json");
      if (!r.reached) throw Unreachable("POST /sweeps: " + r.error);
      if (r.status != 201) {
        log << "sandpile-study: " << name << ": POST /sweeps: HTTP " << r.status << ": " << r.body << "\n";
        return r.status >= 500 ? 3 : 2;
      }
      sweep = json::parse(r.body).at("sweepID").get<std::string>();
      fs::create_directories(options.state_dir);
      writeFile(stateFile, sweep + "\n" + request + "\n");
      log << name << ": submitted sweep " << sweep << "\n";
    } else {
      log << name << ": following sweep " << sweep << "\n";
    }
    json status;
    std::string last;
    for (;;) {
      status = getJson(http, "/sweeps/" + sweep);
      const std::string s = status.value("status", "");
      char line[200];
      std::snprintf(line, sizeof line, "%s: %s %.0f%%, %d of %d children successful", name.c_str(), s.c_str(),
                    status.value("progress", 0.0), status["counts"].value("successful", 0), status.value("children", 0));
      if (line != last) log << line << "\n" << std::flush;
      last = line;
      if (s == "successful" || s == "failed" || s == "dismissed") break;
      std::this_thread::sleep_for(std::chrono::duration<double>(options.poll_seconds));
    }
    // Written beside, then moved into place: a part's directory is whole or absent.
    const fs::path partial = dir.string() + ".partial";
    fs::remove_all(partial);
    json meta = collect(http, part, sweep, partial, log);
    meta["part"] = name;
    meta["title"] = part.value("title", "");
    meta["sweep"] = sweep;
    meta["status"] = status.value("status", "");
    meta["created"] = status.value("created", "");
    meta["finished"] = status.value("finished", json());
    meta["label"] = options.label;
    writeFile(partial / "meta.json", meta.dump(2) + "\n");
    fs::remove_all(dir);
    fs::rename(partial, dir);
    log << name << ": results in " << dir.string() << "\n";
    return meta["status"] == "successful" ? 0 : 1;
  } catch (const Unreachable& e) {
    log << "sandpile-study: " << name << ": server unreachable: " << e.what() << "\n";
    return 3;
  } catch (const std::exception& e) {
    log << "sandpile-study: " << name << ": " << e.what() << "\n";
    return 3;
  }
}

}  // namespace sandpile::study
