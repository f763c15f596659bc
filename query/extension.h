// The query layer as SQL (docs/QUERY.md): table-valued functions visibility(camera),
// occlusion(camera), spatial_order(camera) and the scalar amodal_mask(camera, object[, kind
// [, format]]). Built twice from extension.cc: as the loadable module build/lib/sg3d.so
// (`.load build/lib/sg3d` in the sqlite3 shell, entry point sqlite3_sg3d_init) and linked into
// the CLI, which registers the same functions on its own connections.
#pragma once

struct sqlite3;

namespace sg3d::query {

// Registers the functions on `db`. Returns an SQLite result code; `*error` (sqlite3_malloc'd)
// may be set on failure.
int RegisterFunctions(sqlite3* db, char** error);

}  // namespace sg3d::query
