// Kept apart from the store so migrations and store report errors alike.
#include "db/sqlite_status.h"

#include <sqlite3.h>

namespace vigil {

Status SqliteStatus(sqlite3* db, int rc, const std::string& path) {
  const std::string what = db != nullptr ? sqlite3_errmsg(db) : sqlite3_errstr(rc);
  switch (rc & 0xff) {
    case SQLITE_FULL:
      return Status::IoError(what + " (" + path +
                             ": the disk is full; nothing was written, retry when there is space)");
    case SQLITE_READONLY:
      return Status::IoError(what + " (" + path + ": the file or its folder is read-only)");
    case SQLITE_CANTOPEN:
      return Status::IoError(what + " (" + path +
                             ": cannot open or create the file, its -wal or its -shm file)");
    case SQLITE_IOERR:
      return Status::IoError(what + " (" + path + ": the operating system reported an I/O error)");
    case SQLITE_PERM:
    case SQLITE_AUTH:
      return Status::IoError(what + " (" + path + ": permission denied)");
    case SQLITE_CORRUPT:
    case SQLITE_NOTADB:
      return Status::IoError(what + " (" + path + ": not a vigil database, or damaged)");
    case SQLITE_CONSTRAINT:
    case SQLITE_MISMATCH:
    case SQLITE_RANGE:
    case SQLITE_TOOBIG:
      return Status::InvalidArgument(what);
    default:
      return Status::IoError(what);
  }
}

}  // namespace vigil
