// Camera-dependent relationships, computed lazily for any camera from what the database holds
// (docs/QUERY.md): visibility and amodal masks, occlusion, spatial order.
// One SceneQuery per connection, reading through that connection (the host connection when
// it runs as SQL functions): it reads the mesh, objects and rooms, builds the Embree scenes,
// and caches each camera's cast. Before every answer it asks the connection whether the data
// changed (PRAGMA data_version for other connections' commits, the connection's own change
// count for its own writes) and reloads if so; it keeps no prepared statement between calls,
// so the host can close its connection at any time.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "db/database.h"
#include "query/camera_spec.h"
#include "util/rle.h"

namespace sg3d::query {

struct VisibilityRow {
  int64_t object_id = 0;
  std::string cls;
  int64_t visible_pixels = 0;                          // first hit on the object
  int64_t amodal_pixels = 0;                           // the ray meets the object at any depth
  double occluded_fraction = 0;                        // 1 − visible / amodal
  std::optional<double> truncated_fraction;            // of its surface outside the image (pinhole)
  int bbox_x = 0, bbox_y = 0, bbox_w = 0, bbox_h = 0;  // of the visible pixels; 0 if none
};

struct OcclusionRow {
  int64_t occluder = 0, occludee = 0;
  int64_t pixels = 0;   // of the occludee's amodal mask where the occluder is hit first
  double fraction = 0;  // pixels / the occludee's amodal pixels
};

// "a is <horizontal> / <depth> / <vertical> of b" as seen from the camera; empty = too close to
// call (within the margin).
struct SpatialRow {
  std::string kind;  // object | room
  int64_t a = 0, b = 0;
  std::string horizontal;  // left | right | ""
  std::string depth;       // front | behind | ""
  std::string vertical;    // above | below | ""
  // How far apart, m, whatever the margin said: the horizontal offset (pinhole: camera x;
  // panorama: the arc at the nearer centre's range), the depth (pinhole: camera z; panorama:
  // range) and the height of the centres.
  double horizontal_m = 0, depth_m = 0, vertical_m = 0;
};

// "subject <predicate> object", one row per direction (docs/QUERY.md): the camera's own
// predicates (left of, right of, in front of, behind, above, below, occludes, occluded by) and
// the stored ones (in same room, larger than, smaller than, on, supports, inside, contains).
struct RelationRow {
  int64_t subject = 0;
  std::string predicate;
  int64_t object = 0;
  std::optional<double> value;  // m, a fraction or a ratio by predicate; none for some
};

// Which nodes a camera relation covers: those the camera sees (at least one pixel where a ray's
// first hit is theirs: an object's faces, a room's faces), or every one with a centre.
enum class Scope { kSeen, kAll };

enum class MaskKind { kAmodal, kVisible, kOccluded };

// The pixels where the camera sees structure of one class (table face_structure): the first
// hit is a wall, floor, ceiling, door or window face that no object holds.
struct StuffRow {
  std::string cls;  // wall | floor | ceiling | door | window
  int64_t pixels = 0;
  int bbox_x = 0, bbox_y = 0, bbox_w = 0, bbox_h = 0;
  Rle mask;  // row-major over the camera's image, as Mask
  // With `amodal`: the class's pixels behind the objects too (the first face beyond an object
  // that is no object's), and their count; visible ⊆ amodal.
  int64_t amodal_pixels = 0;
  Rle amodal_mask;
};

class SceneQuery {
 public:
  // Reads through `db`, which must outlive it; fails if the database has no mesh.
  explicit SceneQuery(db::Database& db);
  ~SceneQuery();
  SceneQuery(const SceneQuery&) = delete;
  SceneQuery& operator=(const SceneQuery&) = delete;

  CameraSpec StoredCamera(int64_t camera_id);
  CameraSpec NamedCamera(const std::string& name);

  // Objects the camera's rays meet, by id.
  const std::vector<VisibilityRow>& Visibility(const CameraSpec& camera);
  // Pairs with at least one pixel of occlusion, by occludee then occluder.
  const std::vector<OcclusionRow>& Occlusion(const CameraSpec& camera);
  // Pairs (a < b) of objects, then of rooms, in `scope`.
  std::vector<SpatialRow> SpatialOrder(const CameraSpec& camera, Scope scope = Scope::kSeen);
  // Both directions of every relation between the objects in `scope`, by subject, object.
  std::vector<RelationRow> SpatialRelation(const CameraSpec& camera, Scope scope = Scope::kSeen);
  // Every predicate SpatialRelation gives, with its inverse (itself for "in same room").
  static const std::vector<std::pair<std::string, std::string>>& Predicates();
  // Row-major over the camera's image. Fails for an unknown object.
  Rle Mask(const CameraSpec& camera, int64_t object_id, MaskKind kind);
  // The structure classes the camera sees, each with at least one pixel, in the order of
  // StructureClass (wall, floor, ceiling, door, window). Disjoint from every object's visible
  // mask. Empty where the database has no face_structure rows (built before schema 12).
  // `amodal` adds each class's amodal mask (one more cast, of the pixels objects cover).
  std::vector<StuffRow> Stuff(const CameraSpec& camera, bool amodal = false);

  // Margin of every spatial relation, m (the official code: 0.10).
  double spatial_margin = 0.10;
  size_t cache_capacity = 4;  // cameras kept
  // How often the scene was (re)loaded from the database: 1 after the first answer.
  size_t loads() const { return loads_; }

 private:
  struct Impl;
  struct View;
  // Reloads the scene if the database changed since it was read: every public query calls it
  // first (two pragma reads, a few microseconds).
  void Refresh();
  // The camera's cast, from the cache or made now. Call after Refresh().
  const View& GetView(const CameraSpec& camera);
  db::Database& db_;
  std::unique_ptr<Impl> impl_;
  size_t loads_ = 0;
};

}  // namespace sg3d::query
