// The job store's checkpoints, series and outputs (job_store.h): a running job's checkpoint
// with the series rows sampled up to it, in one transaction; the outputs of a finished job; and
// the stored series read whole or streamed in chunks. Series are stored as chunked float64
// BLOBs, little-endian whatever the machine. The rest of the store is in job_store.cpp.
#include "job_store.h"

#include <sqlite3.h>

#include "job_store_impl.h"
#include "sqlite_statement.h"

#include <algorithm>
#include <bit>
#include <cstring>
#include <limits>
#include <mutex>

namespace sandpile {

using namespace store_sql;

namespace {

// Rows of one column in one series_chunks BLOB: 64 KiB of float64 per chunk.
constexpr std::size_t kChunkRows = 8192;

// float64 <-> little-endian bytes (the stored format, whatever the machine).
void appendLittleEndian(std::vector<std::uint8_t>& out, const double* values, std::size_t n) {
  const std::size_t at = out.size();
  out.resize(at + 8 * n);
  if constexpr (std::endian::native == std::endian::little) {
    if (n != 0) std::memcpy(out.data() + at, values, 8 * n);
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      const auto bits = std::bit_cast<std::uint64_t>(values[i]);
      for (int b = 0; b < 8; ++b) out[at + 8 * i + b] = static_cast<std::uint8_t>(bits >> (8 * b));
    }
  }
}

void readLittleEndian(const std::uint8_t* bytes, std::size_t n, std::vector<double>& out) {
  out.resize(n);
  if constexpr (std::endian::native == std::endian::little) {
    if (n != 0) std::memcpy(out.data(), bytes, 8 * n);
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      std::uint64_t bits = 0;
      for (int b = 0; b < 8; ++b) bits |= std::uint64_t{bytes[8 * i + b]} << (8 * b);
      out[i] = std::bit_cast<double>(bits);
    }
  }
}

// The one text column of a (job_id -> text) row; nothing when there is no row or it is NULL.
std::optional<std::string> selectText(sqlite3* db, const char* sql, const std::string& id) {
  Statement s(db, sql);
  s.bindText(1, id);
  if (!s.step() || s.isNull(0)) return std::nullopt;
  return s.text(0);
}

// Rows of the job's stored series (those of its first column; all columns are stored
// together) and the next chunk index.
std::pair<std::size_t, std::int64_t> storedRows(sqlite3* db, const std::string& id) {
  Statement s(db,
              "SELECT COALESCE(SUM(rows), 0), COUNT(*) FROM series_chunks"
              " WHERE job_id = ? AND column_index = 0");
  s.bindText(1, id);
  if (!s.step()) throw StoreError("job store: counting series chunks returned nothing");
  return {static_cast<std::size_t>(s.int64(0)), s.int64(1)};
}

// Appends the rows of `series` beyond those stored (series is the whole series so far), and
// the columns when none are stored yet; inside the caller's write transaction.
void appendSeries(sqlite3* db, const std::string& id, const Series& series) {
  const auto& columns = series.columns();
  std::vector<std::pair<std::string, std::string>> stored;
  {
    Statement s(db, "SELECT name, unit FROM series_columns WHERE job_id = ? ORDER BY column_index");
    s.bindText(1, id);
    while (s.step()) stored.emplace_back(s.text(0), s.text(1));
  }
  if (stored.empty()) {
    Statement s(db, "INSERT INTO series_columns (job_id, column_index, name, unit) VALUES (?, ?, ?, ?)");
    for (std::size_t c = 0; c < columns.size(); ++c) {
      s.bindText(1, id).bindInt64(2, static_cast<std::int64_t>(c));
      s.bindText(3, columns[c].name).bindText(4, columns[c].unit);
      s.run();
      s.reset();
    }
  } else {
    bool same = stored.size() == columns.size();
    for (std::size_t c = 0; same && c < columns.size(); ++c)
      same = stored[c].first == columns[c].name && stored[c].second == columns[c].unit;
    if (!same) throw StoreError("job store: job " + id + ": the series' columns differ from the stored ones");
  }
  const auto [have, nextChunk] = storedRows(db, id);
  const std::size_t rows = series.rows();
  if (rows < have)
    throw StoreError("job store: job " + id + " has " + std::to_string(have) +
                     " series rows stored, more than the " + std::to_string(rows) + " given");
  Statement s(db,
              "INSERT INTO series_chunks (job_id, column_index, chunk_index, rows, data)"
              " VALUES (?, ?, ?, ?, ?)");
  std::vector<std::uint8_t> bytes;
  for (std::size_t c = 0; c < columns.size(); ++c) {
    const std::vector<double>& values = columns[c].values;
    std::int64_t chunk = nextChunk;
    for (std::size_t first = have; first < rows; first += kChunkRows, ++chunk) {
      const std::size_t n = std::min(kChunkRows, rows - first);
      bytes.clear();
      appendLittleEndian(bytes, values.data() + first, n);
      s.bindText(1, id).bindInt64(2, static_cast<std::int64_t>(c));
      s.bindInt64(3, chunk).bindInt64(4, static_cast<std::int64_t>(n));
      s.bindBlob(5, bytes.data(), bytes.size());
      s.run();
      s.reset();
    }
  }
}

}  // namespace

void JobStore::saveCheckpoint(const std::string& id, std::uint64_t step,
                              const std::vector<std::uint8_t>& bytes) {
  if (step > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
    throw StoreError("job store: checkpoint step " + std::to_string(step) + " out of range");
  std::lock_guard lock(impl_->mutex);
  // Replaces the previous checkpoint; nothing happens for an unknown job.
  Statement s(impl_->db,
              "INSERT INTO checkpoints (job_id, step, bytes, at)"
              " SELECT ?1, ?2, ?3, ?4 WHERE EXISTS (SELECT 1 FROM jobs WHERE id = ?1)"
              " ON CONFLICT (job_id) DO UPDATE SET step = excluded.step, bytes = excluded.bytes,"
              " at = excluded.at");
  s.bindText(1, id).bindInt64(2, static_cast<std::int64_t>(step));
  s.bindBlob(3, bytes.data(), bytes.size()).bindText(4, utcNow());
  s.run();
}

bool JobStore::saveCheckpoint(const std::string& id, std::uint64_t step,
                              const std::vector<std::uint8_t>& bytes, const Series& series) {
  if (step > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
    throw StoreError("job store: checkpoint step " + std::to_string(step) + " out of range");
  std::lock_guard lock(impl_->mutex);
  sqlite3* db = impl_->db;
  Transaction transaction(db, Transaction::Kind::Write);
  if (selectStatus(db, id) != JobStatus::Running) return false;  // rolls back: nothing stored
  appendSeries(db, id, series);
  Statement s(db,
              "INSERT INTO checkpoints (job_id, step, bytes, at) VALUES (?1, ?2, ?3, ?4)"
              " ON CONFLICT (job_id) DO UPDATE SET step = excluded.step, bytes = excluded.bytes,"
              " at = excluded.at");
  s.bindText(1, id).bindInt64(2, static_cast<std::int64_t>(step));
  s.bindBlob(3, bytes.data(), bytes.size()).bindText(4, utcNow());
  s.run();
  transaction.commit();
  return true;
}

void JobStore::discardProgress(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  sqlite3* db = impl_->db;
  Transaction transaction(db, Transaction::Kind::Write);
  deleteRows(db, id, {"checkpoints", "series_chunks", "series_columns"});
  transaction.commit();
}

Series JobStore::series(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  sqlite3* db = impl_->db;
  Transaction transaction(db, Transaction::Kind::Read);  // one snapshot: columns and chunks
  Series out;
  {
    Statement s(db, "SELECT name, unit FROM series_columns WHERE job_id = ? ORDER BY column_index");
    s.bindText(1, id);
    while (s.step()) out.addColumn(s.text(0), s.text(1));
  }
  Statement s(db,
              "SELECT column_index, rows, data FROM series_chunks WHERE job_id = ?"
              " ORDER BY column_index, chunk_index");
  s.bindText(1, id);
  std::vector<double> block;
  while (s.step()) {
    const auto c = static_cast<std::size_t>(s.int64(0));
    const auto n = static_cast<std::size_t>(s.int64(1));
    const auto [data, size] = s.blob(2);
    if (c >= out.columns().size() || size != 8 * n)
      throw StoreError("job store: a series chunk of job " + id + " is damaged");
    readLittleEndian(data, n, block);
    auto& values = out.columns()[c].values;
    values.insert(values.end(), block.begin(), block.end());
  }
  for (const auto& column : out.columns())
    if (column.values.size() != out.rows())
      throw StoreError("job store: the series columns of job " + id + " differ in length");
  transaction.commit();
  return out;
}

std::optional<std::vector<std::uint8_t>> JobStore::checkpoint(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db, "SELECT bytes FROM checkpoints WHERE job_id = ?");
  s.bindText(1, id);
  if (!s.step()) return std::nullopt;
  const auto [data, size] = s.blob(0);
  return std::vector<std::uint8_t>(data, data + size);
}

bool JobStore::deleteOutputs(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  sqlite3* db = impl_->db;
  Transaction transaction(db, Transaction::Kind::Write);
  const auto status = selectStatus(db, id);
  if (!status || !isFinal(*status)) return false;
  deleteRows(db, id, {"checkpoints", "series_chunks", "series_columns", "results", "spectra"});
  const std::string now = utcNow();
  Statement s(db,
              "UPDATE jobs SET message = message || CASE WHEN message = '' THEN '' ELSE '; ' END || ?2,"
              " updated = ?3 WHERE id = ?1");
  s.bindText(1, id).bindText(2, "outputs deleted at " + now).bindText(3, now);
  s.run();
  transaction.commit();
  return true;
}

std::uint64_t JobStore::usedBytes() {
  std::int64_t pages = 0, free_pages = 0, page_size = 0;
  {
    std::lock_guard lock(impl_->mutex);
    const auto pragma = [&](const char* sql) {
      Statement s(impl_->db, sql);
      return s.step() ? s.int64(0) : 0;
    };
    pages = pragma("PRAGMA page_count");
    free_pages = pragma("PRAGMA freelist_count");
    page_size = pragma("PRAGMA page_size");
  }
  return static_cast<std::uint64_t>(std::max<std::int64_t>(0, pages - free_pages) * page_size);
}

bool JobStore::finishJob(const std::string& id, const JobOutputs& outputs, const std::string& message) {
  std::lock_guard lock(impl_->mutex);
  sqlite3* db = impl_->db;
  Transaction transaction(db, Transaction::Kind::Write);
  if (selectStatus(db, id) != JobStatus::Running) return false;  // rolls back: nothing stored

  appendSeries(db, id, outputs.series);
  deleteRows(db, id, {"checkpoints"});
  if (!outputs.results_json.empty()) {
    Statement s(db, "INSERT INTO results (job_id, json) VALUES (?, ?)");
    s.bindText(1, id).bindText(2, outputs.results_json);
    s.run();
  }
  if (!outputs.spectrum_csv.empty() || !outputs.spectrum_json.empty()) {
    Statement s(db, "INSERT INTO spectra (job_id, csv, json) VALUES (?, ?, ?)");
    s.bindText(1, id).bindTextOrNull(2, outputs.spectrum_csv).bindTextOrNull(3, outputs.spectrum_json);
    s.run();
  }
  const std::string now = utcNow();
  {
    Statement s(db,
                "UPDATE jobs SET status = 'successful', message = ?2, updated = ?3, finished = ?3,"
                " progress = 100, eta_seconds = 0 WHERE id = ?1");
    s.bindText(1, id).bindText(2, message).bindText(3, now);
    s.run();
  }
  insertHistory(db, id, JobStatus::Successful, message, now);
  transaction.commit();
  return true;
}

std::optional<std::string> JobStore::results(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  return selectText(impl_->db, "SELECT json FROM results WHERE job_id = ?", id);
}

std::optional<std::string> JobStore::spectrumCsv(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  return selectText(impl_->db, "SELECT csv FROM spectra WHERE job_id = ?", id);
}

std::optional<std::string> JobStore::spectrumJson(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  return selectText(impl_->db, "SELECT json FROM spectra WHERE job_id = ?", id);
}

std::vector<std::pair<std::string, std::string>> JobStore::seriesColumns(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db, "SELECT name, unit FROM series_columns WHERE job_id = ? ORDER BY column_index");
  s.bindText(1, id);
  std::vector<std::pair<std::string, std::string>> columns;
  while (s.step()) columns.emplace_back(s.text(0), s.text(1));
  return columns;
}

std::size_t JobStore::readSeries(
    const std::string& id, const std::vector<std::string>& columns,
    const std::function<void(std::size_t, const std::vector<std::vector<double>>&)>& f) {
  // First the column indices and sizes, in one snapshot.
  std::vector<std::int64_t> indices;
  std::int64_t chunks = 0;
  std::size_t rows = 0;
  {
    std::lock_guard lock(impl_->mutex);
    sqlite3* db = impl_->db;
    Transaction transaction(db, Transaction::Kind::Read);
    if (!selectStatus(db, id)) return 0;  // unknown job: no rows
    std::vector<std::string> stored;
    {
      Statement s(db, "SELECT name FROM series_columns WHERE job_id = ? ORDER BY column_index");
      s.bindText(1, id);
      while (s.step()) stored.push_back(s.text(0));
    }
    for (const std::string& name : columns) {
      const auto it = std::find(stored.begin(), stored.end(), name);
      if (it == stored.end())
        throw StoreError("job store: job " + id + " has no series column \"" + name + "\"");
      indices.push_back(it - stored.begin());
    }
    Statement s(db,
                "SELECT COUNT(*), COALESCE(SUM(rows), 0) FROM series_chunks"
                " WHERE job_id = ? AND column_index = ?");
    for (std::int64_t index : indices) {
      s.bindText(1, id).bindInt64(2, index);
      if (!s.step()) throw StoreError("job store: counting series chunks returned nothing");
      chunks = std::max(chunks, s.int64(0));
      rows = std::max(rows, static_cast<std::size_t>(s.int64(1)));
      s.reset();
    }
    transaction.commit();
  }

  // Then one chunk index at a time across the requested columns. The store's lock is not
  // held while f runs (f may be slow, e.g. writing to a network client, or use the store);
  // the outputs of a successful job are written once, in finishJob, and never change, so
  // the chunks read under separate locks belong together.
  std::size_t first_row = 0;
  std::vector<std::vector<double>> block(indices.size());
  for (std::int64_t chunk = 0; chunk < chunks; ++chunk) {
    {
      std::lock_guard lock(impl_->mutex);
      Statement s(impl_->db,
                  "SELECT rows, data FROM series_chunks"
                  " WHERE job_id = ? AND column_index = ? AND chunk_index = ?");
      for (std::size_t c = 0; c < indices.size(); ++c) {
        s.bindText(1, id).bindInt64(2, indices[c]).bindInt64(3, chunk);
        block[c].clear();
        if (s.step()) {
          const auto n = static_cast<std::size_t>(s.int64(0));
          const auto [data, size] = s.blob(1);
          if (size != 8 * n)
            throw StoreError("job store: series chunk " + std::to_string(chunk) + " of column \"" +
                             columns[c] + "\" of job " + id + " is damaged");
          readLittleEndian(data, n, block[c]);
        }
        s.reset();
      }
    }
    std::size_t block_rows = 0;
    for (const auto& values : block) block_rows = std::max(block_rows, values.size());
    f(first_row, block);
    first_row += block_rows;
  }
  return rows;
}

}  // namespace sandpile
