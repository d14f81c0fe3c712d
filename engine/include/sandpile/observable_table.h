// The one table of the observables (paper §3-§6): per observable its spec flag, the
// dimensions it exists in, its columns with their units, how one sample of it is computed,
// its part of the run fingerprint and its cost (its columns). The series' columns
// (Simulation::setUpSeries), the sampling (the Sampling effect), validate()'s dimension checks
// and the cost model's channels are all built from it, so they cannot disagree on order or
// count; tests/observable_table_test.cpp holds the schema's observables against it.
//
// The rows are in the series' column order. Two rows have no flag: `t` (every series starts
// with the time) and `feeding` (added by scene.feed.pauses, the mode-memory experiment).
//
// Adding an observable (docs/architecture.md "Add an observable"): its flag and unit in
// Observables (config.h), its field in the job spec's table and schema, one row here (in the
// position its columns take) with its sample function, and a test against a closed form.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <vector>

#include "sandpile/byte_stream.h"
#include "sandpile/config.h"

namespace sandpile {

struct ObservableColumn {
  std::string name, unit;
};

class ObservableSample;  // one sample's inputs and output (observable_table.cpp)

struct ObservableInfo {
  const char* name;          // observables.<name>, or the column of a row without a flag
  bool Observables::*flag;   // the spec's flag; nullptr: on by the rule of `on`
  bool in_2d, in_3d;         // the dimensions it exists in (validate() refuses it elsewhere)
  const char* description;   // what it is, with its unit (the schema's text)
  // Whether the job records it (its flag, or the rule of a row without one).
  bool (*on)(const JobConfig&);
  // Its columns in the job's dimension, with units, in the order sample() pushes them.
  std::vector<ObservableColumn> (*columns)(const JobConfig&);
  // One sample: pushes one value per column.
  void (*sample)(ObservableSample&);
  // The run fingerprint: its position among the six flag bytes the old Observables struct
  // had (-1: not one of them), and the bytes it adds after them where it changes the series
  // (nullptr: none), written in the order of extra_rank, so that every stored job keeps its
  // fingerprint.
  int flag_byte;
  int extra_rank;
  void (*extra)(ByteWriter&, const JobConfig&);
};

std::span<const ObservableInfo> observableTable();
// Whether a job records the row: on, in the job's dimension (validate() refuses a flag of the
// other dimension; a config that skipped it records nothing of it).
bool recorded(const ObservableInfo& row, const JobConfig& config);

// The series' columns of a job: empty when it records no flagged observable; else `t`, then
// every row that is on, in the table's order.
std::vector<ObservableColumn> seriesColumns(const JobConfig& config);
// Its number of columns (the cost model's channels per sample).
std::size_t seriesWidth(const JobConfig& config);
// The sampling's part of the run fingerprint (Sampling, effects.cpp).
void putObservablesFingerprint(ByteWriter& w, const JobConfig& config);

}  // namespace sandpile
