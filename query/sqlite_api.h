// The SQLite API for the query layer's SQL files. Compiled into the CLI, they call libsqlite3;
// compiled into the loadable module (SG3D_SQLITE_EXTENSION), every sqlite3_* call goes through
// the host's API table, set by the module's entry point (extension.cc), so that the module
// works inside any host, whichever SQLite it links.
#pragma once

#ifdef SG3D_SQLITE_EXTENSION
#include <sqlite3ext.h>
SQLITE_EXTENSION_INIT3
#else
#include <sqlite3.h>
#endif
