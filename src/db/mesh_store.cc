#include "db/mesh_store.h"

#include <cstring>

#include "sql/db_sql.h"
#include "util/blob.h"
#include "util/checksum.h"
#include "util/error.h"

namespace sg3d::db {

namespace {
std::string BlobChecksum(BlobView v, BlobView f) {
  Fnv1a64 h;
  h.Update(v.data, v.size);
  h.Update(f.data, f.size);
  return h.HexDigest();
}
std::string BlobChecksum(const std::string& v, const std::string& f) {
  return BlobChecksum(BlobView{v.data(), v.size()}, BlobView{f.data(), f.size()});
}
}  // namespace

std::string MeshChecksum(const Mesh& mesh) {
  return BlobChecksum(EncodeFloat32(mesh.vertices), EncodeUint32(mesh.faces));
}

int64_t WriteMesh(Database& db, int64_t building_id, const Mesh& mesh,
                  const std::string& source_path) {
  const std::string v = EncodeFloat32(mesh.vertices);
  const std::string f = EncodeUint32(mesh.faces);
  Statement s = db.Prepare(sql::kInsertMesh);
  s.BindAll(building_id, static_cast<int64_t>(mesh.NumVertices()),
            static_cast<int64_t>(mesh.NumFaces()), BlobView{v.data(), v.size()},
            BlobView{f.data(), f.size()});
  if (mesh.vertex_colors.empty()) {
    s.Bind(6, std::nullopt);
  } else {
    s.Bind(6, BlobView{mesh.vertex_colors.data(), mesh.vertex_colors.size()});
  }
  s.Bind(7, BlobChecksum(v, f)).Bind(8, source_path);
  while (s.Step()) {
  }
  return db.LastInsertRowId();
}

std::string StoredMeshChecksum(Database& db) {
  Statement s = db.Prepare(sql::kSelectMeshChecksum);
  if (!s.Step()) Fail(db.path(), ": the database holds no mesh (run `sg3d ingest` first)");
  return s.Text(0);
}

Mesh ReadMesh(Database& db) {
  Statement s = db.Prepare(sql::kSelectMesh);
  if (!s.Step()) Fail(db.path(), ": the database holds no mesh (run `sg3d ingest` first)");
  const auto nv = static_cast<size_t>(s.Int(0));
  const auto nf = static_cast<size_t>(s.Int(1));
  Mesh mesh;
  const BlobView v = s.Blob(2), f = s.Blob(3);
  mesh.vertices = DecodeFloat32(v.data, v.size, 3 * nv, db.path() + ": mesh.vertices");
  mesh.faces = DecodeUint32(f.data, f.size, 3 * nf, db.path() + ": mesh.faces");
  if (!s.IsNull(4)) {
    const BlobView c = s.Blob(4);
    if (c.size != 3 * nv) {
      Fail(db.path(), ": mesh.vertex_colors: blob holds ", c.size, " bytes, expected ", 3 * nv);
    }
    mesh.vertex_colors.resize(c.size);
    std::memcpy(mesh.vertex_colors.data(), c.data, c.size);
  }
  const std::string checksum = BlobChecksum(v, f);
  if (checksum != s.Text(5)) {
    Fail(db.path(), ": mesh.checksum: stored ", s.Text(5), " but the blobs hash to ", checksum,
         " (the mesh is corrupt)");
  }
  for (uint32_t i : mesh.faces) {
    if (i >= nv) Fail(db.path(), ": mesh.faces: vertex index ", i, " out of range (", nv, ")");
  }
  return mesh;
}

}  // namespace sg3d::db
