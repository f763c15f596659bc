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
};

enum class MaskKind { kAmodal, kVisible, kOccluded };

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
  // Pairs (a < b) of objects, then of rooms, whose centres the camera sees (pinhole: in front
  // and inside the image; panorama: all). No ray cast.
  std::vector<SpatialRow> SpatialOrder(const CameraSpec& camera);
  // Row-major over the camera's image. Fails for an unknown object.
  Rle Mask(const CameraSpec& camera, int64_t object_id, MaskKind kind);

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
