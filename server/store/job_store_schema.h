// The job store's schema versions (job_store_schema.cpp). A new version is one more migration
// there and JobStore::kSchemaVersion + 1.
#pragma once

#include <sqlite3.h>

namespace sandpile {

// PRAGMA user_version: the schema version of the database.
int userVersion(sqlite3* db);

// Takes the schema from its version to JobStore::kSchemaVersion and records that version,
// inside the caller's write transaction.
void migrateSchema(sqlite3* db);

}  // namespace sandpile
