// spatial_order(camera [, scope]): for each pair of objects (then rooms) the camera sees (scope
// 'seen', the default) or of all of them ('all'), left/right, front/behind and above/below as
// seen from it, beyond a 0.10 m margin (docs/QUERY.md).
//
//   .load build/lib/sg3d
//   SELECT a, b, horizontal, depth FROM spatial_order(2) WHERE kind = 'object';
#include "query/table_function.h"

namespace sg3d::query {
namespace {

struct Table {
  static constexpr const char* kName = "spatial_order";
  static constexpr const char* kSchema =
      "CREATE TABLE x(kind TEXT, a INTEGER, b INTEGER, horizontal TEXT, depth TEXT, "
      "vertical TEXT, camera HIDDEN, scope HIDDEN)";
  enum Column { kKind, kA, kB, kHorizontal, kDepth, kVertical, kCamera, kScope };
  static constexpr bool kHasScope = true;
  using Row = SpatialRow;

  static std::vector<Row> Rows(SceneQuery& q, const CameraSpec& camera, Scope scope) {
    return q.SpatialOrder(camera, scope);
  }

  static void Result(sqlite3_context* ctx, const Row& r, int column) {
    switch (column) {
      case kKind:
        return ResultText(ctx, r.kind);
      case kA:
        return sqlite3_result_int64(ctx, r.a);
      case kB:
        return sqlite3_result_int64(ctx, r.b);
      case kHorizontal:
        return ResultText(ctx, r.horizontal);
      case kDepth:
        return ResultText(ctx, r.depth);
      case kVertical:
        return ResultText(ctx, r.vertical);
      default:
        return sqlite3_result_null(ctx);
    }
  }
};

}  // namespace

int RegisterSpatialOrder(sqlite3* db, Connection* connection) {
  return TableFunction<Table>::Register(db, connection);
}

}  // namespace sg3d::query
