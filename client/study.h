// sandpile-study: the paper's study run through the service's API, part by part, and the report
// generated from the committed results (docs/reproduction.md; issue 16).
//
// A part is one sweep request with a title and what to fetch besides the sweep's own results
// (docs/reproduction/parts/NAME.json). `run` submits it to a running server (or, when the
// state file names a sweep the server still holds, follows that one: a restarted server
// resumes its children), waits, and writes the part's results under OUT/NAME: results.csv and
// results.json (the sweep's table), children.csv (one row per child job), and what the part
// asks to fetch ("fetch": {"mode_memory": true} mode-memory.csv; {"series": {"children", "channels",
// "every"}} series-K.csv, thinned; {"f_w_lengths": [L, ...]} f-w-length.csv, f(w) of windows of
// each length [sqrt(d/g)] of every child's N_l and N_r; {"k_l_summary": true} two columns of
// children.csv, k_l_mean and k_l_active, each child's whole k_l series reduced to its mean and
// its share above k_a), then meta.json last. A part whose meta.json
// says "successful" is not run again. `report` reads only those files.
#pragma once

#include <map>
#include <ostream>
#include <string>
#include <vector>

namespace sandpile::study {

struct RunOptions {
  std::string parts_dir = "docs/reproduction/parts";  // NAME.json
  std::string out_dir = "docs/reproduction";          // OUT/NAME/
  std::string state_dir = "var/reproduction";         // NAME.sweep: the sweep id of a part under way
  std::string server = "http://127.0.0.1:8080";
  std::string token;
  double poll_seconds = 10.0;
  std::string label;                                  // written to meta.json (e.g. the commit)
};

// Runs one part to its end; 0 when every child succeeded (or it had already), 1 when the sweep
// failed or was dismissed (its results are written all the same), 2 on a bad part file, 3 when
// the server cannot be reached.
int runPart(const std::string& name, const RunOptions& options, std::ostream& log);

// For each part (every one under parts_dir when `names` is empty): the server's estimate of its
// sweep (POST /sweeps?dry_run=true: nothing is stored) beside what it cost when it ran (its
// meta.json), and what the parts still to run come to. 0, 2 on a bad part file, 3 when the
// server cannot be reached.
int planParts(std::vector<std::string> names, const RunOptions& options, std::ostream& out);

struct ReportOptions {
  std::string out_dir = "docs/reproduction";  // the parts' results, as runPart writes them
  std::string markdown = "docs/reproduction.md";
  std::string plot_dir = "docs/reproduction";  // the report's SVG figures
  std::string parts_dir = "docs/reproduction/parts";  // the parts not yet run are listed from here
  // What each model reading does (the ms-* parts, docs/model-sensitivity.md); empty: the file
  // model-sensitivity.md beside `markdown`.
  std::string sensitivity;
};

// Writes the report (and the model-sensitivity page) from whatever parts have results; a result whose parts are missing says
// which part to run. 0, or 2 when a results file cannot be read.
int writeReport(const ReportOptions& options, std::ostream& log);

// A CSV file as the service writes it: '#' lines skipped, the first other line the header.
struct CsvTable {
  std::vector<std::string> header;
  std::vector<std::vector<std::string>> rows;
  int column(const std::string& name) const;  // -1 when absent
  // The number in a row's column; NaN when the column is absent, the cell empty or not a number.
  double number(std::size_t row, const std::string& name) const;
  std::string text(std::size_t row, const std::string& name) const;
};
// Throws std::runtime_error naming the file when it cannot be read.
CsvTable readCsv(const std::string& path);
// Quoted where needed (RFC 4180).
std::string csvField(const std::string& value);

}  // namespace sandpile::study
