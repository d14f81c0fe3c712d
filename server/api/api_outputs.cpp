// The API handlers of a successful job's outputs (api_handlers.h): results, series, spectrum,
// mode memory, the kinetic-energy profile, and their plots.
#include "api_handlers.h"


#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <map>
#include <set>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "job_document.h"
#include "analysis_output.h"
#include "job_results.h"
#include "jobspec.h"
#include "svg_plot.h"
#include "sandpile/number_text.h"
#include "api_support.h"

namespace sandpile {

using namespace api_detail;

namespace {

constexpr std::size_t kSeriesChunkBytes = 64 * 1024;


// Why a job has no outputs yet (or never will).
ApiResponse notSuccessfulProblem(const JobRecord& job) {
  const json extra = {{"job_status", toString(job.status)}};
  switch (job.status) {
    case JobStatus::Accepted:
      return problem(problems::kJobNotReady, "job is accepted (queued, not started yet)", extra);
    case JobStatus::Running:
      return problem(problems::kJobNotReady,
                     "job is running (" + std::to_string(progressPercent(job)) + " %)", extra);
    case JobStatus::Failed:
      return problem(problems::kJobFailed,
                     "job failed: " + (job.message.empty() ? "(no message)" : job.message), extra);
    case JobStatus::Dismissed:
      return problem(problems::kJobDismissed, "job was dismissed; it has no outputs", extra);
    case JobStatus::Successful:
      break;
  }
  return internalProblem();
}


// ---- Series as CSV ------------------------------------------------------------------------

// Thrown from inside readSeries' callback to stop it when the client has gone.
struct ClientGone {};


// A column of the kinetic-energy profile (served by /kinetic-energy, not by /series).
bool isProfileColumn(const std::string& name) {
  return name.rfind(kKineticEnergyColumnPrefix, 0) == 0;
}


// Streams the CSV of `names` (head first), block by block from the store: never the whole
// body in memory.
ApiResponse csvStream(JobStore& store, const std::string& id, std::vector<std::string> names, std::string head) {
  ApiResponse response;
  response.content_type = "text/csv; charset=utf-8";
  response.stream = [&store, id, names = std::move(names), head = std::move(head)](const ChunkWriter& write) {
    std::string buffer = head;
    buffer.reserve(kSeriesChunkBytes + 4096);
    try {
      store.readSeries(id, names, [&](std::size_t, const std::vector<std::vector<double>>& block) {
        const std::size_t rows = block.empty() ? 0 : block.front().size();
        for (std::size_t row = 0; row < rows; ++row) {
          for (std::size_t c = 0; c < block.size(); ++c) {
            if (c) buffer += ',';
            appendCsvNumber(buffer, block[c][row]);
          }
          buffer += '\n';
          if (buffer.size() >= kSeriesChunkBytes) {
            if (!write(buffer.data(), buffer.size())) throw ClientGone{};
            buffer.clear();
          }
        }
      });
    } catch (...) {
      return false;
    }
    return buffer.empty() || write(buffer.data(), buffer.size());
  };
  return response;
}

}  // namespace

std::optional<JobRecord> ApiHandlers::successfulJob(const ApiRequest& request, ApiResponse* refusal) {
  auto job = findJob(request, refusal);
  if (job && job->status != JobStatus::Successful) {
    *refusal = notSuccessfulProblem(*job);
    job.reset();
  }
  return job;
}

// GET /jobs/{id}/results
ApiResponse ApiHandlers::results(const ApiRequest& request) {
  ApiResponse refusal;
  const auto job = successfulJob(request, &refusal);
  if (!job) return refusal;
  auto text = store_.results(request.id);
  if (!text) return problem(problems::kNotFound, "job " + request.id + " has no results");
  ApiResponse response;
  response.body = std::move(*text);
  return response;
}

// GET /jobs/{id}/series?channels=&format=
ApiResponse ApiHandlers::series(const ApiRequest& request) {
  std::string format;
  bool units = true;
  if (auto bad = tableParameters(request, {"channels", "format", "units"}, &format, &units)) return *bad;
  ApiResponse refusal;
  const auto job = successfulJob(request, &refusal);
  if (!job) return refusal;

  const auto columns = store_.seriesColumns(request.id);
  if (columns.empty())
    return problem(problems::kNotFound, "job " + request.id + " has no series stored");
  // The kinetic-energy profile's columns are left out here: /kinetic-energy serves them.
  std::vector<std::string> available;
  bool profile = false;
  for (const auto& column : columns) {
    if (isProfileColumn(column.first)) profile = true;
    else available.push_back(column.first);
  }
  const std::string elsewhere =
      profile ? " (the kinetic-energy profile's columns are at /jobs/" + request.id + "/kinetic-energy)" : "";

  std::vector<std::string> names;
  if (const auto channels = request.param("channels")) {
    // A bounded list, each name once (in the order first given): a list that repeats a name
    // would otherwise multiply the CSV's width and the store reads.
    const std::size_t items = static_cast<std::size_t>(std::count(channels->begin(), channels->end(), ',')) + 1;
    if (items > options_.max_list_items)
      return problem(problems::kInvalidParameter,
                     "channels lists " + std::to_string(items) + " names; at most " +
                         std::to_string(options_.max_list_items) + " are allowed (available: " +
                         joined(available, ", ") + ")",
                     {{"parameter", "channels"}, {"limit", options_.max_list_items}});
    std::vector<std::string> unknown;
    std::size_t start = 0;
    while (true) {
      const std::size_t comma = channels->find(',', start);
      std::string name = channels->substr(start, comma == std::string::npos ? std::string::npos
                                                                           : comma - start);
      if (std::find(available.begin(), available.end(), name) == available.end())
        unknown.push_back(quote(name));
      else if (std::find(names.begin(), names.end(), name) == names.end())
        names.push_back(std::move(name));
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
    if (!unknown.empty())
      return problem(problems::kInvalidParameter,
                     "unknown channel" + std::string(unknown.size() == 1 ? " " : "s ") +
                         joined(unknown, ", ") + "; available: " + joined(available, ", ") + elsewhere,
                     {{"parameter", "channels"}, {"available", available}});
  } else {
    names = available;
  }
  std::vector<std::string> unitsOf;
  for (const std::string& name : names)
    for (const auto& column : columns)
      if (column.first == name) unitsOf.push_back(column.second);

  if (format == "json") return seriesJson(request.id, names, unitsOf);

  const std::string head = seriesCsvHeader(names, unitsOf);
  return csvStream(store_, request.id, names, units ? head : withoutCommentLines(head));
}

ApiResponse ApiHandlers::seriesJson(const std::string& id, const std::vector<std::string>& names,
                       const std::vector<std::string>& units) {
  std::vector<std::vector<double>> values(names.size());
  const std::size_t rows =
      store_.readSeries(id, names, [&](std::size_t, const std::vector<std::vector<double>>& block) {
        for (std::size_t c = 0; c < block.size() && c < values.size(); ++c)
          values[c].insert(values[c].end(), block[c].begin(), block[c].end());
      });
  json columns = json::array();
  json data = json::object();
  for (std::size_t c = 0; c < names.size(); ++c) {
    columns.push_back({{"name", names[c]}, {"unit", units[c]}});
    data[names[c]] = values[c];  // non-finite values are written as null
  }
  return jsonResponse(200, {{"columns", columns}, {"rows", rows}, {"data", data}});
}

// GET /jobs/{id}/spectrum?format=&units=
ApiResponse ApiHandlers::spectrum(const ApiRequest& request) {
  std::string format;
  bool units = true;
  if (auto bad = tableParameters(request, {"format", "units"}, &format, &units)) return *bad;
  ApiResponse refusal;
  const auto job = successfulJob(request, &refusal);
  if (!job) return refusal;
  auto text = format == "csv" ? store_.spectrumCsv(request.id) : store_.spectrumJson(request.id);
  if (!text || text->empty())
    return problem(problems::kNotFound,
                   "job " + request.id +
                       " has no spectrum: the analysis was disabled or the series is shorter "
                       "than one spectrum segment (see analysis_messages in its results)");
  ApiResponse response;
  response.content_type = format == "csv" ? "text/csv; charset=utf-8" : "application/json";
  response.body = format == "csv" && !units ? withoutCommentLines(std::move(*text)) : std::move(*text);
  return response;
}

// GET /jobs/{id}/spectrum.svg: log-log S(f) of x_top, its standard-error band and the fit.
ApiResponse ApiHandlers::spectrumPlot(const ApiRequest& request) {
  ApiResponse refusal;
  const auto job = successfulJob(request, &refusal);
  if (!job) return refusal;
  const auto text = store_.spectrumJson(request.id);
  const json spectrum = text && !text->empty() ? json::parse(*text, nullptr, false) : json();
  if (!spectrum.is_object() || !spectrum.contains("x_top") || !spectrum["x_top"].is_object())
    return problem(problems::kNotFound,
                   "job " + request.id +
                       " has no spectrum of x_top: the analysis was disabled or the series is "
                       "shorter than one spectrum segment (see analysis_messages in its results)");
  const auto numbers = [](const json& array) {
    std::vector<double> values;
    if (array.is_array())
      for (const json& v : array) values.push_back(v.is_number() ? v.get<double>() : NAN);
    return values;
  };
  const json& x = spectrum["x_top"];
  SpectrumPlot plot;
  plot.f = numbers(x.value("f", json()));
  plot.S = numbers(x.value("S", json()));
  plot.S_stderr = numbers(x.value("S_stderr", json()));
  plot.S_fit = numbers(x.value("S_fit", json()));
  if (spectrum.contains("units") && spectrum["units"].is_object()) {
    plot.f_unit = spectrum["units"].value("f", plot.f_unit);
    plot.S_unit = spectrum["units"].value("x_top", plot.S_unit);
  }
  const auto results = store_.results(request.id);
  const json r = results ? json::parse(*results, nullptr, false) : json();
  if (r.is_object() && r.contains("alpha") && r["alpha"].is_object()) {
    const json& alpha = r["alpha"];
    if (alpha.value("value", json()).is_number()) plot.alpha = alpha["value"].get<double>();
    if (alpha.value("stderr", json()).is_number()) plot.alpha_stderr = alpha["stderr"].get<double>();
    const json range = alpha.value("fit_range", json());
    if (range.is_array() && range.size() == 2 && range[0].is_number() && range[1].is_number()) {
      plot.f_lo = range[0].get<double>();
      plot.f_hi = range[1].get<double>();
    }
  }
  plot.title = "Spectrum of x_top, job " + request.id;
  return svgResponse(spectrumSvg(plot));
}

// GET /jobs/{id}/series.svg?channel=: one channel against t, min/max-downsampled.
ApiResponse ApiHandlers::seriesPlot(const ApiRequest& request) {
  if (auto bad = repeatedParameter(request, {"channel"})) return *bad;
  ApiResponse refusal;
  const auto job = successfulJob(request, &refusal);
  if (!job) return refusal;
  const std::string channel = request.param("channel").value_or("x_top");
  const auto columns = store_.seriesColumns(request.id);
  if (columns.empty())
    return problem(problems::kNotFound, "job " + request.id + " has no series stored");
  std::vector<std::string> available;
  std::string unit, t_unit = "sqrt(d/g)";
  bool found = false, has_t = false;
  for (const auto& [name, u] : columns) {
    if (isProfileColumn(name)) continue;  // /kinetic-energy.svg draws the profile
    available.push_back(name);
    if (name == channel) found = true, unit = u;
    if (name == "t") has_t = true, t_unit = u;
  }
  if (!found || !has_t)
    return problem(problems::kInvalidParameter,
                   "unknown channel " + quote(channel) + "; available: " + joined(available, ", "),
                   {{"parameter", "channel"}, {"available", available}});
  SeriesPlot plot;
  store_.readSeries(request.id, {"t", channel},
                   [&](std::size_t, const std::vector<std::vector<double>>& block) {
                     plot.t.insert(plot.t.end(), block[0].begin(), block[0].end());
                     plot.y.insert(plot.y.end(), block[1].begin(), block[1].end());
                   });
  plot.name = channel;
  plot.unit = unit;
  plot.t_unit = t_unit;
  plot.title = channel + " of job " + request.id;
  return svgResponse(seriesSvg(plot));
}

// ---- The mode-memory experiment ---------------------------------------------------------

// GET /jobs/{id}/mode-memory (Tables SM1, SM2) and /jobs/{id}/mode-memory-cycles (one row per
// stop/restart cycle): CSV made from the key mode_memory of the stored results.json.
ApiResponse ApiHandlers::modeMemory(const ApiRequest& request) { return modeMemoryCsv(request, false); }
ApiResponse ApiHandlers::modeMemoryCycles(const ApiRequest& request) { return modeMemoryCsv(request, true); }

ApiResponse ApiHandlers::modeMemoryCsv(const ApiRequest& request, bool cycles) {
  if (auto bad = repeatedParameter(request, {"units"})) return *bad;
  bool units = true;
  if (auto bad = unitsParameter(request, &units)) return *bad;
  ApiResponse refusal;
  const auto job = successfulJob(request, &refusal);
  if (!job) return refusal;
  const auto text = store_.results(request.id);
  const json results = text ? json::parse(*text, nullptr, false) : json();
  if (!results.is_object() || !results.contains("mode_memory") || !results["mode_memory"].is_object())
    return problem(problems::kNotFound,
                   "job " + request.id +
                       " has no mode-memory tables: its spec has no scene.feed.pauses.enabled, or the "
                       "analysis did not compute them (see analysis_messages in its results)");
  ApiResponse response;
  response.content_type = "text/csv; charset=utf-8";
  response.body = cycles ? sandpile::modeMemoryCyclesCsv(results["mode_memory"])
                         : sandpile::modeMemoryTablesCsv(results["mode_memory"]);
  if (!units) response.body = withoutCommentLines(std::move(response.body));
  return response;
}

// ---- The kinetic-energy profile ----------------------------------------------------------

std::optional<ApiHandlers::StoredProfile> ApiHandlers::storedProfile(const ApiRequest& request,
                                                                     ApiResponse* refusal) {
  const auto job = successfulJob(request, refusal);
  if (!job) return std::nullopt;
  const SpecResult spec = parseJobSpec(job->spec_json);
  if (!spec.ok() || !spec.config.observables.kinetic_energy_profile) {
    *refusal = problem(problems::kNotFound,
                       "job " + request.id +
                           " has no kinetic-energy profile: its spec has observables.kinetic_energy_profile "
                           "false (set it true, 2D only, to record one)");
    return std::nullopt;
  }
  StoredProfile profile;
  profile.bins = kineticEnergyBins(spec.config.scene, spec.config.observables);
  profile.sample_interval = spec.config.run.sample_interval;
  std::map<std::string, std::string> stored;
  for (const auto& [name, unit] : store_.seriesColumns(request.id)) stored[name] = unit;
  profile.columns.push_back("t");
  for (std::size_t b = 0; b < profile.bins.count; ++b) profile.columns.push_back(kineticEnergyColumn(b));
  for (const std::string& name : profile.columns)
    if (!stored.count(name)) {
      *refusal = problem(problems::kNotFound, "job " + request.id + " has no stored column " + name +
                                                  " of its kinetic-energy profile");
      return std::nullopt;
    }
  profile.t_unit = stored["t"];
  return profile;
}

// GET /jobs/{id}/kinetic-energy: the profile as CSV, one row per sample, one column per bin.
ApiResponse ApiHandlers::kineticEnergy(const ApiRequest& request) {
  if (auto bad = repeatedParameter(request, {"units"})) return *bad;
  bool units = true;
  if (auto bad = unitsParameter(request, &units)) return *bad;
  ApiResponse refusal;
  const auto profile = storedProfile(request, &refusal);
  if (!profile) return refusal;
  const std::string head = kineticEnergyCsvHeader(profile->bins, profile->t_unit);
  return csvStream(store_, request.id, profile->columns, units ? head : withoutCommentLines(head));
}

// GET /jobs/{id}/kinetic-energy.svg?scale=linear|log&decades=N: the profile as a grey-scale
// heat map, time along x, at most kMaxColumns time columns (each the mean of its samples) and
// kMaxRows x rows (each the sum of its bins).
ApiResponse ApiHandlers::kineticEnergyPlot(const ApiRequest& request) {
  constexpr std::size_t kMaxColumns = 600, kMaxRows = 400;
  if (auto bad = repeatedParameter(request, {"scale", "decades"})) return *bad;
  const std::string scale = request.param("scale").value_or("linear");
  if (scale != "linear" && scale != "log")
    return problem(problems::kInvalidParameter, "scale must be linear or log, not " + quote(scale),
                   {{"parameter", "scale"}});
  int decades = 4;
  if (const auto text = request.param("decades")) {
    const auto value = parseInteger(*text);
    if (!value || *value < 1 || *value > 12)
      return problem(problems::kInvalidParameter,
                     "decades (of the log scale) must be an integer from 1 to 12, not " + quote(*text),
                     {{"parameter", "decades"}});
    decades = static_cast<int>(*value);
  }
  ApiResponse refusal;
  const auto profile = storedProfile(request, &refusal);
  if (!profile) return refusal;

  // The samples first (t alone), then every column once, into at most kMaxColumns means.
  std::size_t samples = 0;
  store_.readSeries(request.id, {"t"}, [&](std::size_t, const std::vector<std::vector<double>>& block) {
    samples += block[0].size();
  });
  const std::size_t bins = profile->bins.count;
  const std::size_t columns = std::min(samples, kMaxColumns);
  const std::size_t group = (bins + kMaxRows - 1) / kMaxRows;  // bins per x row
  const std::size_t rows = (bins + group - 1) / group;
  HeatMapPlot plot;
  plot.log_scale = scale == "log";
  plot.decades = decades;
  plot.t_unit = profile->t_unit;
  plot.value_label = "kinetic energy";
  plot.value_unit = "m g d";
  plot.title = "Kinetic energy over x and t, job " + request.id;
  plot.note = "per x bin of " + numberText(profile->bins.width * static_cast<double>(group)) + " d" +
              (samples > columns ? ", each time column the mean of its samples" : "") +
              (samples == 0 ? "; no samples" : "");
  for (std::size_t r = 0; r <= rows; ++r)
    plot.x_edges.push_back(r == rows ? profile->bins.right : profile->bins.lower(r * group));
  // Column c holds the samples [first(c), first(c + 1)); a sample is drawn over the sample
  // interval that ends at its time.
  const auto columnOf = [&](std::size_t sample) { return sample * columns / samples; };
  const auto first = [&](std::size_t c) { return (c * samples + columns - 1) / columns; };
  plot.t_edges.assign(samples > 0 ? columns + 1 : 0, 0.0);
  plot.values.assign(columns * rows, 0.0);
  if (samples > 0) {
    store_.readSeries(request.id, profile->columns, [&](std::size_t at, const std::vector<std::vector<double>>& block) {
      const std::vector<double>& t = block[0];
      for (std::size_t k = 0; k < t.size() && at + k < samples; ++k) {
        const std::size_t c = columnOf(at + k);
        if (at + k == first(c)) plot.t_edges[c] = t[k] - profile->sample_interval;
        if (at + k + 1 == samples) plot.t_edges[columns] = t[k];
        for (std::size_t b = 1; b < block.size(); ++b)
          if (k < block[b].size()) plot.values[c * rows + (b - 1) / group] += block[b][k];
      }
    });
    for (std::size_t c = 0; c < columns; ++c) {
      const double n = static_cast<double>(first(c + 1) - first(c));
      for (std::size_t r = 0; r < rows; ++r) plot.values[c * rows + r] /= n;
    }
  }
  return svgResponse(heatMapSvg(plot));
}

}  // namespace sandpile
