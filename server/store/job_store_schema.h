// The job store's schema versions (job_store_schema.cpp). A new version is one more migration
// there and JobStore::kSchemaVersion + 1.
#pragma once

#include <sqlite3.h>

#include <string>

namespace sandpile {

// PRAGMA user_version: the schema version of the database.
int userVersion(sqlite3* db);

// An existing store file, checked before the store opens it for writing, through a read-only
// connection that writes nothing to it: a file that is not SQLite, is damaged (PRAGMA
// quick_check) or has a schema version this build does not know throws a StoreError naming the
// file and the problem. A missing or empty file passes (the store creates it).
void checkStoreFile(const std::string& path);

// Takes the schema from its version to JobStore::kSchemaVersion and records that version,
// inside the caller's write transaction.
void migrateSchema(sqlite3* db);

}  // namespace sandpile
