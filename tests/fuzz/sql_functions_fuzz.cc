// The query layer's SQL functions on an in-memory database holding one box, two objects and a
// stored camera: the input is the camera argument (text), then an object id after a NUL.
// Cameras beyond 64 × 64 pixels are skipped (a cast costs time, not coverage).
#include <cstring>

#include "db/database.h"
#include "db/mesh_store.h"
#include "query/camera_spec.h"
#include "query/extension.h"
#include "tests/fuzz/fuzz_support.h"

namespace {

sg3d::db::Database& Db() {
  static std::unique_ptr<sg3d::db::Database> db = [] {
    auto d = sg3d::db::Database::Open(":memory:");
    d->Exec(
        "INSERT INTO building (id, name) VALUES (1, 'b');"
        "INSERT INTO object (id, building_id, class, location_x, location_y, location_z) "
        "VALUES (1, 1, 'chair', 3, 0, 1), (2, 1, 'tv', 5, 0, 1);"
        "INSERT INTO camera (id, building_id, name, projection, width, height, fx, fy, cx, cy,"
        " fov_h, fov_v, px, py, pz, qw, qx, qy, qz) VALUES (1, 1, 'c', 'pinhole', 32, 32, 16,"
        " 16, 16, 16, 90, 90, 0, 0, 1, 0.5, -0.5, 0.5, -0.5)");
    sg3d::Mesh m;
    // Two unit squares facing the camera, at x = 3 and x = 5.
    m.vertices = {3, -1, 0, 3, 1, 0, 3, 1, 2, 3, -1, 2, 5, -1, 0, 5, 1, 0, 5, 1, 2, 5, -1, 2};
    m.faces = {0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7};
    sg3d::db::WriteMesh(*d, 1, m, "fuzz");
    d->Exec("INSERT INTO face_segment (face_id, object_id) VALUES (0, 1), (1, 1), (2, 2), (3, 2)");
    if (sg3d::query::RegisterFunctions(d->RawHandle(), nullptr) != 0) std::abort();
    return d;
  }();
  return *db;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const auto* nul = static_cast<const uint8_t*>(std::memchr(data, 0, size));
  const std::string camera(reinterpret_cast<const char*>(data), nul ? nul - data : size);
  const int64_t object = nul && nul + 1 < data + size ? nul[1] % 4 : 1;
  try {  // a JSON camera too large to cast quickly is skipped
    const sg3d::query::CameraSpec c = sg3d::query::CameraFromJson(camera);
    if (int64_t{c.width} * c.height > 64 * 64) return 0;
  } catch (const sg3d::Error&) {
  }
  sg3d::db::Database& db = Db();
  for (const char* sql : {"SELECT count(*), total(visible_pixels) FROM visibility(?1)",
                          "SELECT count(*) FROM occlusion(?1)",
                          "SELECT count(*) FROM spatial_order(?1)",
                          "SELECT length(amodal_mask(?1, ?2, 'occluded', 'png'))"}) {
    sg3d::fuzz::Expect([&] {
      sg3d::db::Statement s = db.Prepare(sql);
      s.Bind(1, camera).Bind(2, static_cast<long long>(object));
      while (s.Step()) {
      }
    });
  }
  return 0;
}
