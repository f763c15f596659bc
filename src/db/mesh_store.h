// The mesh table: the building's triangle mesh in the one blob encoding (util/blob.h).
#pragma once

#include <cstdint>
#include <string>

#include "db/database.h"
#include "geometry/mesh.h"

namespace sg3d::db {

// FNV-1a 64 over the encoded vertex blob, then the face blob.
std::string MeshChecksum(const Mesh& mesh);

// Inserts the mesh of `building_id`; returns its id. Face properties are not stored.
int64_t WriteMesh(Database& db, int64_t building_id, const Mesh& mesh,
                  const std::string& source_path);

// Reads the stored mesh, checking blob sizes against the counts and the checksum.
// Throws sg3d::Error naming the database if there is none or it is corrupt.
Mesh ReadMesh(Database& db);

// The checksum stored with the mesh (ReadMesh verifies it against the blobs), read without the
// blobs: enough to tell whether two databases, or one database at two times, hold one mesh.
// Throws naming the database if there is no mesh.
std::string StoredMeshChecksum(Database& db);

}  // namespace sg3d::db
