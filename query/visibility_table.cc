// visibility(camera): the objects a camera's rays meet, with visible and amodal pixel counts,
// occluded and truncated fractions and the visible box (docs/QUERY.md).
//
//   .load build/lib/sg3d
//   SELECT object_id, class, visible_pixels, occluded_fraction FROM visibility(3);
//   SELECT * FROM visibility('{"position": [1, 2, 1.5], "yaw": 90}');
#include "query/table_function.h"

namespace sg3d::query {
namespace {

struct Table {
  static constexpr const char* kName = "visibility";
  static constexpr const char* kSchema =
      "CREATE TABLE x(object_id INTEGER, class TEXT, visible_pixels INTEGER, "
      "amodal_pixels INTEGER, occluded_fraction REAL, truncated_fraction REAL, "
      "bbox_x INTEGER, bbox_y INTEGER, bbox_w INTEGER, bbox_h INTEGER, camera HIDDEN)";
  enum Column {
    kObjectId,
    kClass,
    kVisiblePixels,
    kAmodalPixels,
    kOccludedFraction,
    kTruncatedFraction,
    kBboxX,
    kBboxY,
    kBboxW,
    kBboxH,
    kCamera
  };
  using Row = VisibilityRow;

  static constexpr bool kHasScope = false;
  static std::vector<Row> Rows(SceneQuery& q, const CameraSpec& camera, Scope) {
    return q.Visibility(camera);
  }

  static void Result(sqlite3_context* ctx, const Row& r, int column) {
    const bool box = r.visible_pixels > 0;  // no visible pixel: no box (NULL)
    switch (column) {
      case kObjectId:
        return sqlite3_result_int64(ctx, r.object_id);
      case kClass:
        return ResultText(ctx, r.cls);
      case kVisiblePixels:
        return sqlite3_result_int64(ctx, r.visible_pixels);
      case kAmodalPixels:
        return sqlite3_result_int64(ctx, r.amodal_pixels);
      case kOccludedFraction:
        return sqlite3_result_double(ctx, r.occluded_fraction);
      case kTruncatedFraction:
        if (!r.truncated_fraction) return sqlite3_result_null(ctx);
        return sqlite3_result_double(ctx, *r.truncated_fraction);
      case kBboxX:
        return box ? sqlite3_result_int(ctx, r.bbox_x) : sqlite3_result_null(ctx);
      case kBboxY:
        return box ? sqlite3_result_int(ctx, r.bbox_y) : sqlite3_result_null(ctx);
      case kBboxW:
        return box ? sqlite3_result_int(ctx, r.bbox_w) : sqlite3_result_null(ctx);
      case kBboxH:
        return box ? sqlite3_result_int(ctx, r.bbox_h) : sqlite3_result_null(ctx);
      default:
        return sqlite3_result_null(ctx);
    }
  }
};

}  // namespace

int RegisterVisibility(sqlite3* db, Connection* connection) {
  return TableFunction<Table>::Register(db, connection);
}

}  // namespace sg3d::query
