// SQLite, the job store's way (server/store/*.cpp): every statement a Statement
// (prepared, finalised in its destructor, every return code checked, values only through bound
// parameters) and every group of statements a Transaction (BEGIN IMMEDIATE for writes, rolled
// back in its destructor unless committed). Only the store's files include it.
#pragma once

#include <sqlite3.h>

#include <cctype>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>
#include <utility>

#include "job_store.h"

namespace sandpile::store_sql {

[[noreturn]] inline void fail(sqlite3* db, const std::string& what) {
  const int code = sqlite3_errcode(db) & 0xff;  // the primary result code
  const bool storage = code == SQLITE_FULL || code == SQLITE_IOERR || code == SQLITE_READONLY ||
                       code == SQLITE_CANTOPEN || code == SQLITE_PERM;
  std::string why = sqlite3_errmsg(db);
  // The operating system's reason (ENOSPC, EROFS, EACCES, ...) where SQLite's text hides it.
  if (storage && sqlite3_system_errno(db) != 0)
    why += std::string(" (") + std::strerror(sqlite3_system_errno(db)) + ")";
  throw StoreError("job store: " + what + ": " + why, code == SQLITE_BUSY || code == SQLITE_LOCKED,
                   storage);
}

// One prepared statement. Parameters are 1-based, columns 0-based, as in SQLite.
class Statement {
 public:
  Statement(sqlite3* db, std::string_view sql) : db_(db) {
    const char* tail = nullptr;
    if (sqlite3_prepare_v2(db, sql.data(), static_cast<int>(sql.size()), &stmt_, &tail) != SQLITE_OK)
      fail(db, "cannot prepare \"" + std::string(sql) + "\"");
    if (stmt_ == nullptr) throw StoreError("job store: empty SQL statement");
    // One statement per Statement: a second one would silently never run.
    for (; tail != nullptr && tail < sql.data() + sql.size(); ++tail)
      if (!std::isspace(static_cast<unsigned char>(*tail)) && *tail != ';') {
        sqlite3_finalize(stmt_);
        throw StoreError("job store: more than one statement in \"" + std::string(sql) + "\"");
      }
  }
  ~Statement() { sqlite3_finalize(stmt_); }
  Statement(const Statement&) = delete;
  Statement& operator=(const Statement&) = delete;

  Statement& bindInt64(int index, std::int64_t value) {
    return check(sqlite3_bind_int64(stmt_, index, value), index);
  }
  Statement& bindDouble(int index, double value) {
    return check(sqlite3_bind_double(stmt_, index, value), index);
  }
  Statement& bindText(int index, std::string_view text) {
    return check(sqlite3_bind_text64(stmt_, index, text.data(), text.size(), SQLITE_TRANSIENT,
                                     SQLITE_UTF8), index);
  }
  // Empty text is stored as NULL (idempotency keys, absent spectra).
  Statement& bindTextOrNull(int index, std::string_view text) {
    return text.empty() ? bindNull(index) : bindText(index, text);
  }
  Statement& bindBlob(int index, const void* data, std::size_t size) {
    // A zero-length blob (not NULL): zeroblob, since a null pointer would bind NULL.
    if (size == 0) return check(sqlite3_bind_zeroblob(stmt_, index, 0), index);
    return check(sqlite3_bind_blob64(stmt_, index, data, size, SQLITE_TRANSIENT), index);
  }
  Statement& bindNull(int index) { return check(sqlite3_bind_null(stmt_, index), index); }

  // True while there is a row; false when done; throws on any error.
  bool step() {
    const int rc = sqlite3_step(stmt_);
    if (rc == SQLITE_ROW) return true;
    if (rc == SQLITE_DONE) return false;
    fail(db_, quotedSql() + " failed");
  }
  // Runs a statement that returns no rows.
  void run() {
    if (step()) throw StoreError("job store: unexpected row from " + quotedSql());
  }
  // Ready to run again with new bindings.
  void reset() {
    if (sqlite3_reset(stmt_) != SQLITE_OK) fail(db_, "cannot reset a statement");
    if (sqlite3_clear_bindings(stmt_) != SQLITE_OK) fail(db_, "cannot clear bindings");
  }

  bool isNull(int column) const { return sqlite3_column_type(stmt_, column) == SQLITE_NULL; }
  std::int64_t int64(int column) const { return sqlite3_column_int64(stmt_, column); }
  double real(int column) const { return sqlite3_column_double(stmt_, column); }
  std::string text(int column) const {  // NULL reads as ""
    const auto* p = reinterpret_cast<const char*>(sqlite3_column_text(stmt_, column));
    if (p == nullptr) {
      checkNoMemory();
      return {};
    }
    return std::string(p, static_cast<std::size_t>(sqlite3_column_bytes(stmt_, column)));
  }
  // The BLOB's bytes, valid until the next step/reset; (nullptr, 0) for an empty one.
  std::pair<const std::uint8_t*, std::size_t> blob(int column) const {
    const auto* p = static_cast<const std::uint8_t*>(sqlite3_column_blob(stmt_, column));
    const auto n = static_cast<std::size_t>(sqlite3_column_bytes(stmt_, column));
    if (p == nullptr) checkNoMemory();
    return {p, p == nullptr ? 0 : n};
  }

 private:
  // The statement's SQL in double quotes, appended piece by piece: GCC 12 warns (-Wrestrict, a
  // false positive) on "\"" + std::string(...) once this is inlined.
  std::string quotedSql() const {
    std::string text(1, '"');
    text += sqlite3_sql(stmt_);
    text += '"';
    return text;
  }
  Statement& check(int rc, int index) {
    if (rc != SQLITE_OK) fail(db_, "cannot bind parameter " + std::to_string(index));
    return *this;
  }
  // The column accessors return a null pointer both for NULL and when out of memory.
  void checkNoMemory() const {
    if (sqlite3_errcode(db_) == SQLITE_NOMEM) fail(db_, "reading a column");
  }

  sqlite3* db_;
  sqlite3_stmt* stmt_ = nullptr;
};

inline void execute(sqlite3* db, std::string_view sql) {
  Statement s(db, sql);
  while (s.step()) {
  }
}

// BEGIN IMMEDIATE (writes: the write lock at once, so no deadlock-prone lock upgrade) or a
// deferred BEGIN (reads: one snapshot over several statements). Rolls back unless committed.
class Transaction {
 public:
  enum class Kind { Read, Write };
  Transaction(sqlite3* db, Kind kind) : db_(db) {
    execute(db, kind == Kind::Write ? "BEGIN IMMEDIATE" : "BEGIN");
  }
  ~Transaction() {
    // SQLite may already have rolled back by itself after some errors (SQLITE_FULL, ...).
    if (!committed_ && sqlite3_get_autocommit(db_) == 0) {
      sqlite3_stmt* rollback = nullptr;
      if (sqlite3_prepare_v2(db_, "ROLLBACK", -1, &rollback, nullptr) == SQLITE_OK) sqlite3_step(rollback);
      sqlite3_finalize(rollback);  // a destructor cannot throw; nothing else to do
    }
  }
  Transaction(const Transaction&) = delete;
  Transaction& operator=(const Transaction&) = delete;
  void commit() {
    execute(db_, "COMMIT");
    committed_ = true;
  }

 private:
  sqlite3* db_;
  bool committed_ = false;
};

}  // namespace sandpile::store_sql
