// Schema migrations: the numbered SQL scripts that build vigil's database,
// and the code that brings a file up to date.
//
// A database records in table schema_version every migration applied to it.
// ApplyMigrations runs each missing script in its own transaction, together
// with its schema_version row, so a file is always exactly at one version:
// a script that fails leaves the previous version intact. A file whose
// version is newer than the newest script is refused, because this code
// cannot know what the newer schema means. Scripts are never edited once
// released; a schema change is a new script at the end of the list.
#pragma once

#include <string>
#include <vector>

#include "core/status.h"

struct sqlite3;

namespace vigil {

struct Migration {
  int version;      // 1, 2, ...: consecutive
  const char* sql;  // one or more statements
};

// vigil's scripts, in version order.
const std::vector<Migration>& SchemaMigrations();

// Brings `db` to the last version in `migrations` (tests pass their own
// list). `path` names the file in errors. Returns the resulting version.
Result<int> ApplyMigrations(sqlite3* db, const std::vector<Migration>& migrations, const std::string& path,
                            long long now_ms);

// The version recorded in `db` (0 for a new file).
Result<int> SchemaVersion(sqlite3* db);

}  // namespace vigil
