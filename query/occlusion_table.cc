// occlusion(camera): pairs where one object hides part of another from the camera: the
// occludee's amodal pixels where the occluder is hit first, and their share (docs/QUERY.md).
//
//   .load build/lib/sg3d
//   SELECT * FROM occlusion(1) ORDER BY fraction DESC LIMIT 5;
#include "query/table_function.h"

namespace sg3d::query {
namespace {

struct Table {
  static constexpr const char* kName = "occlusion";
  static constexpr const char* kSchema =
      "CREATE TABLE x(occluder INTEGER, occludee INTEGER, pixels INTEGER, fraction REAL, "
      "camera HIDDEN)";
  enum Column { kOccluder, kOccludee, kPixels, kFraction, kCamera };
  using Row = OcclusionRow;

  static constexpr bool kHasScope = false;
  static std::vector<Row> Rows(SceneQuery& q, const CameraSpec& camera, Scope) {
    return q.Occlusion(camera);
  }

  static void Result(sqlite3_context* ctx, const Row& r, int column) {
    switch (column) {
      case kOccluder:
        return sqlite3_result_int64(ctx, r.occluder);
      case kOccludee:
        return sqlite3_result_int64(ctx, r.occludee);
      case kPixels:
        return sqlite3_result_int64(ctx, r.pixels);
      case kFraction:
        return sqlite3_result_double(ctx, r.fraction);
      default:
        return sqlite3_result_null(ctx);
    }
  }
};

}  // namespace

int RegisterOcclusion(sqlite3* db, Connection* connection) {
  return TableFunction<Table>::Register(db, connection);
}

}  // namespace sg3d::query
