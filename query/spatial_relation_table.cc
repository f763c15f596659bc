// spatial_relation(camera [, scope]): "subject <predicate> object" for every pair of objects the
// camera sees (scope 'seen', the default) or of all of them ('all'), one row per direction: the
// camera's predicates (left of, right of, in front of, behind, above, below, occludes, occluded
// by) and the stored ones (in same room, larger than, smaller than, on, supports, inside,
// contains), with a value by predicate (docs/QUERY.md). The export reads the same rows.
//
//   .load build/lib/sg3d
//   SELECT predicate, object FROM spatial_relation(2) WHERE subject = 12;
#include "query/table_function.h"

namespace sg3d::query {
namespace {

struct Table {
  static constexpr const char* kName = "spatial_relation";
  static constexpr const char* kSchema =
      "CREATE TABLE x(subject INTEGER, predicate TEXT, object INTEGER, value REAL, "
      "camera HIDDEN, scope HIDDEN)";
  enum Column { kSubject, kPredicate, kObject, kValue, kCamera, kScope };
  static constexpr bool kHasScope = true;
  using Row = RelationRow;

  static std::vector<Row> Rows(SceneQuery& q, const CameraSpec& camera, Scope scope) {
    return q.SpatialRelation(camera, scope);
  }

  static void Result(sqlite3_context* ctx, const Row& r, int column) {
    switch (column) {
      case kSubject:
        return sqlite3_result_int64(ctx, r.subject);
      case kPredicate:
        return ResultText(ctx, r.predicate);
      case kObject:
        return sqlite3_result_int64(ctx, r.object);
      case kValue:
        return r.value ? sqlite3_result_double(ctx, *r.value) : sqlite3_result_null(ctx);
      default:
        return sqlite3_result_null(ctx);
    }
  }
};

}  // namespace

int RegisterSpatialRelation(sqlite3* db, Connection* connection) {
  return TableFunction<Table>::Register(db, connection);
}

}  // namespace sg3d::query
