// Sampled time series: named columns with units, the first column being the time.
#pragma once

#include <string>
#include <vector>

#include "sandpile/byte_stream.h"

namespace sandpile {

struct SeriesColumn {
  std::string name;
  std::string unit;
  std::vector<double> values;
};

class Series {
 public:
  void addColumn(std::string name, std::string unit) {
    columns_.push_back({std::move(name), std::move(unit), {}});
  }
  std::vector<SeriesColumn>& columns() { return columns_; }
  const std::vector<SeriesColumn>& columns() const { return columns_; }
  const SeriesColumn* find(const std::string& name) const {
    for (const auto& c : columns_)
      if (c.name == name) return &c;
    return nullptr;
  }
  std::size_t rows() const { return columns_.empty() ? 0 : columns_.front().values.size(); }

  void serialize(ByteWriter& w) const {
    w.put<std::uint64_t>(columns_.size());
    for (const auto& c : columns_) w.putVector(c.values);
  }
  // Columns (names, units) must already be set up as when it was written.
  void deserialize(ByteReader& r) {
    if (r.get<std::uint64_t>() != columns_.size())
      throw std::runtime_error("checkpoint: series columns differ from the job's observables");
    for (auto& c : columns_) r.getVector(c.values);
  }

 private:
  std::vector<SeriesColumn> columns_;
};

}  // namespace sandpile
