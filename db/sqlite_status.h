// SqliteStatus: one SQLite result code as a vigil Status.
//
// Internal to db/. The message is SQLite's own (sqlite3_errmsg, read at once
// so a later call cannot overwrite it) plus, for the failures an operator
// can fix — a full disk, a read-only file or folder, an I/O error, a file
// that cannot be opened — what happened and to which file. Those, and every
// other failure of the database itself, are Status::IoError; a rejected
// value (a constraint, a type or size limit) is Status::InvalidArgument.
#pragma once

#include <string>

#include "core/status.h"

struct sqlite3;

namespace vigil {

Status SqliteStatus(sqlite3* db, int rc, const std::string& path);

}  // namespace vigil
