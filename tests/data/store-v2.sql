-- tests/data/store-v2.db: a database of schema version 2 (before job_attempts), made with
--   sqlite3 tests/data/store-v2.db < tests/data/store-v2.sql
-- from the version-2 schema (migrateTo1 and migrateTo2 of server/job_store.cpp at that time):
-- a successful job with its 10-row series, a job left running with a checkpoint of the old
-- format (series inside, no checksum envelope), and an accepted job.
PRAGMA journal_mode = DELETE;
CREATE TABLE jobs (
           id TEXT PRIMARY KEY NOT NULL,
           seq INTEGER NOT NULL UNIQUE,
           status TEXT NOT NULL
             CHECK (status IN ('accepted', 'running', 'successful', 'failed', 'dismissed')),
           spec_json TEXT NOT NULL,
           idempotency_key TEXT UNIQUE,
           created TEXT NOT NULL,
           started TEXT NOT NULL DEFAULT '',
           finished TEXT NOT NULL DEFAULT '',
           updated TEXT NOT NULL,
           message TEXT NOT NULL DEFAULT '',
           progress REAL NOT NULL DEFAULT 0,
           sim_time REAL NOT NULL DEFAULT 0,
           steps_per_second REAL NOT NULL DEFAULT 0,
           eta_seconds REAL NOT NULL DEFAULT -1);
CREATE INDEX jobs_status_seq ON jobs (status, seq);
CREATE TABLE status_history (
           job_id TEXT NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
           seq INTEGER NOT NULL,
           status TEXT NOT NULL,
           message TEXT NOT NULL,
           at TEXT NOT NULL,
           PRIMARY KEY (job_id, seq));
CREATE TABLE checkpoints (
           job_id TEXT PRIMARY KEY NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
           step INTEGER NOT NULL,
           bytes BLOB NOT NULL,
           at TEXT NOT NULL);
CREATE TABLE series_columns (
           job_id TEXT NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
           column_index INTEGER NOT NULL,
           name TEXT NOT NULL,
           unit TEXT NOT NULL,
           PRIMARY KEY (job_id, column_index));
CREATE TABLE series_chunks (
           job_id TEXT NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
           column_index INTEGER NOT NULL,
           chunk_index INTEGER NOT NULL,
           rows INTEGER NOT NULL,
           data BLOB NOT NULL,
           PRIMARY KEY (job_id, column_index, chunk_index));
CREATE TABLE results (
           job_id TEXT PRIMARY KEY NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
           json TEXT NOT NULL);
CREATE TABLE spectra (
           job_id TEXT PRIMARY KEY NOT NULL REFERENCES jobs (id) ON DELETE CASCADE,
           csv TEXT,
           json TEXT);
CREATE TABLE sweeps (
           id TEXT PRIMARY KEY NOT NULL,
           seq INTEGER NOT NULL UNIQUE,
           request_json TEXT NOT NULL,
           estimate_json TEXT NOT NULL,
           executor TEXT NOT NULL CHECK (executor IN ('local', 'external')),
           idempotency_key TEXT UNIQUE,
           created TEXT NOT NULL,
           dismissed TEXT NOT NULL DEFAULT '');
ALTER TABLE jobs ADD COLUMN sweep_id TEXT REFERENCES sweeps (id);
ALTER TABLE jobs ADD COLUMN sweep_point INTEGER NOT NULL DEFAULT -1;
ALTER TABLE jobs ADD COLUMN sweep_replica INTEGER NOT NULL DEFAULT -1;
ALTER TABLE jobs ADD COLUMN executor TEXT NOT NULL DEFAULT 'local' CHECK (executor IN ('local', 'external'));
CREATE INDEX jobs_sweep ON jobs (sweep_id, sweep_point, sweep_replica);
INSERT INTO jobs (id, seq, status, spec_json, created, started, finished, updated, message, progress)
  VALUES ('5ac0c0ffee5ac0c0ffee5ac0c0ffee01', 1, 'successful', '{"run":{"duration":5}}',
          '2026-12-01T10:00:00.000Z', '2026-12-01T10:00:01.000Z', '2026-12-01T10:00:09.000Z',
          '2026-12-01T10:00:09.000Z', 'finished', 100);
INSERT INTO status_history VALUES ('5ac0c0ffee5ac0c0ffee5ac0c0ffee01', 1, 'accepted', '', '2026-12-01T10:00:00.000Z');
INSERT INTO status_history VALUES ('5ac0c0ffee5ac0c0ffee5ac0c0ffee01', 2, 'running', 'running', '2026-12-01T10:00:01.000Z');
INSERT INTO status_history VALUES ('5ac0c0ffee5ac0c0ffee5ac0c0ffee01', 3, 'successful', 'finished', '2026-12-01T10:00:09.000Z');
INSERT INTO series_columns VALUES ('5ac0c0ffee5ac0c0ffee5ac0c0ffee01', 0, 't', 'sqrt(d/g)');
-- t = 0.5, 1.0, ..., 5.0 as little-endian float64
INSERT INTO series_chunks VALUES ('5ac0c0ffee5ac0c0ffee5ac0c0ffee01', 0, 0, 10,
  X'000000000000E03F000000000000F03F000000000000F83F0000000000000040000000000000044000000000000008400000000000000C40000000000000104000000000000012400000000000001440');
INSERT INTO results VALUES ('5ac0c0ffee5ac0c0ffee5ac0c0ffee01', '{"state_hash":"0000000000000001"}');
INSERT INTO jobs (id, seq, status, spec_json, created, started, updated, message, progress)
  VALUES ('5ac0c0ffee5ac0c0ffee5ac0c0ffee02', 2, 'running',
          '{"scene":{"table_width":8,"pile":{"settle_time":1}},"run":{"duration":2,"transient":0,"sample_interval":0.1}}',
          '2026-12-01T10:01:00.000Z', '2026-12-01T10:01:01.000Z', '2026-12-01T10:01:05.000Z', 'running', 40);
INSERT INTO status_history VALUES ('5ac0c0ffee5ac0c0ffee5ac0c0ffee02', 1, 'accepted', '', '2026-12-01T10:01:00.000Z');
INSERT INTO status_history VALUES ('5ac0c0ffee5ac0c0ffee5ac0c0ffee02', 2, 'running', 'running', '2026-12-01T10:01:01.000Z');
-- "SPCK", version 3, then state and series as the old Simulation::checkpoint() wrote them
INSERT INTO checkpoints VALUES ('5ac0c0ffee5ac0c0ffee5ac0c0ffee02', 800, X'5350434B030000000102030405060708', '2026-12-01T10:01:04.000Z');
INSERT INTO jobs (id, seq, status, spec_json, created, updated)
  VALUES ('5ac0c0ffee5ac0c0ffee5ac0c0ffee03', 3, 'accepted', '{"run":{"duration":5}}',
          '2026-12-01T10:02:00.000Z', '2026-12-01T10:02:00.000Z');
INSERT INTO status_history VALUES ('5ac0c0ffee5ac0c0ffee5ac0c0ffee03', 1, 'accepted', '', '2026-12-01T10:02:00.000Z');
PRAGMA user_version = 2;
