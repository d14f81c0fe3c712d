// The job store's sweeps (job_store.h): a sweep and its children stored in one transaction,
// listed, and marked dismissed. The rest of the store is in job_store.cpp.
#include "job_store.h"

#include <sqlite3.h>

#include "job_store_impl.h"
#include "sqlite_statement.h"

#include <mutex>

namespace sandpile {

using namespace store_sql;

namespace {

constexpr const char* kSweepColumns =
    "id, seq, request_json, estimate_json, executor, idempotency_key, created, dismissed";

SweepRecord readSweep(const Statement& s) {
  SweepRecord r;
  r.id = s.text(0);
  r.seq = s.int64(1);
  r.request_json = s.text(2);
  r.estimate_json = s.text(3);
  r.executor = s.text(4);
  r.idempotency_key = s.text(5);
  r.created = s.text(6);
  r.dismissed = s.text(7);
  return r;
}

std::optional<SweepRecord> selectSweep(sqlite3* db, const char* where, const std::string& key) {
  Statement s(db, std::string("SELECT ") + kSweepColumns + " FROM sweeps WHERE " + where + " = ?");
  s.bindText(1, key);
  if (!s.step()) return std::nullopt;
  return readSweep(s);
}

}  // namespace

SweepRecord JobStore::createSweep(const std::string& request_json, const std::string& estimate_json,
                                  const std::string& executor,
                                  const std::vector<SweepChildSpec>& children,
                                  const std::string& idempotency_key, bool* created) {
  std::lock_guard lock(impl_->mutex);
  sqlite3* db = impl_->db;
  Transaction transaction(db, Transaction::Kind::Write);
  if (!idempotency_key.empty()) {
    if (auto existing = selectSweep(db, "idempotency_key", idempotency_key)) {
      if (created != nullptr) *created = false;
      return *existing;  // rolls back: nothing written
    }
  }
  const std::string id = newJobId();
  const std::string now = utcNow();
  {
    Statement s(db,
                "INSERT INTO sweeps (id, seq, request_json, estimate_json, executor, idempotency_key,"
                " created) VALUES (?1, (SELECT COALESCE(MAX(seq), 0) + 1 FROM sweeps), ?2, ?3, ?4, ?5, ?6)");
    s.bindText(1, id).bindText(2, request_json).bindText(3, estimate_json).bindText(4, executor);
    s.bindTextOrNull(5, idempotency_key).bindText(6, now);
    s.run();
  }
  {
    Statement s(db,
                "INSERT INTO jobs (id, seq, status, spec_json, created, updated, sweep_id, sweep_point,"
                " sweep_replica, executor) VALUES (?1, (SELECT COALESCE(MAX(seq), 0) + 1 FROM jobs),"
                " 'accepted', ?2, ?3, ?3, ?4, ?5, ?6, ?7)");
    for (const SweepChildSpec& child : children) {
      const std::string childId = newJobId();
      s.bindText(1, childId).bindText(2, child.spec_json).bindText(3, now).bindText(4, id);
      s.bindInt64(5, child.point).bindInt64(6, child.replica).bindText(7, executor);
      s.run();
      s.reset();
      insertHistory(db, childId, JobStatus::Accepted, "child of sweep " + id, now);
    }
  }
  auto record = selectSweep(db, "id", id);
  if (!record) throw StoreError("job store: sweep " + id + " vanished after its insert");
  transaction.commit();
  if (created != nullptr) *created = true;
  return *record;
}

std::optional<SweepRecord> JobStore::sweep(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  return selectSweep(impl_->db, "id", id);
}

std::vector<SweepRecord> JobStore::sweeps(int limit, std::int64_t after_seq) {
  std::vector<SweepRecord> out;
  if (limit <= 0) return out;
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db, std::string("SELECT ") + kSweepColumns +
                             " FROM sweeps WHERE seq > ?1 ORDER BY seq LIMIT ?2");
  s.bindInt64(1, after_seq).bindInt64(2, limit);
  while (s.step()) out.push_back(readSweep(s));
  return out;
}

std::vector<JobRecord> JobStore::sweepJobs(const std::string& sweep_id) {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db, std::string("SELECT ") + kJobColumns +
                             " FROM jobs WHERE sweep_id = ? ORDER BY sweep_point, sweep_replica");
  s.bindText(1, sweep_id);
  std::vector<JobRecord> out;
  while (s.step()) out.push_back(readJob(s));
  return out;
}

bool JobStore::markSweepDismissed(const std::string& id) {
  std::lock_guard lock(impl_->mutex);
  Statement s(impl_->db, "UPDATE sweeps SET dismissed = ?2 WHERE id = ?1 AND dismissed = ''");
  s.bindText(1, id).bindText(2, utcNow());
  s.run();
  return sqlite3_changes(impl_->db) > 0;
}

}  // namespace sandpile
