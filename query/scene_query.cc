#include "query/scene_query.h"

#include <tbb/blocked_range.h>
#include <tbb/combinable.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <list>
#include <map>
#include <unordered_map>

#include "db/database.h"
#include "db/mesh_store.h"
#include "db/readers.h"
#include "raycast/raycast_scene.h"
#include "sql/query_sql.h"
#include "util/error.h"
#include "util/huge_pages.h"

namespace sg3d::query {

struct SceneQuery::View {
  int width = 0, height = 0;
  std::vector<int32_t> visible;   // object index of each pixel's first hit, −1 for none
  std::vector<uint32_t> offsets;  // per pixel: objects the ray meets, nearest first
  std::vector<int32_t> amodal;
  std::vector<VisibilityRow> visibility;
  std::vector<OcclusionRow> occlusion;
  std::vector<char> object_seen, room_seen;  // by index: some pixel's first hit is theirs
  std::vector<uint8_t> stuff;  // StructureClass of each pixel's first hit, kNone on objects
};

struct SceneQuery::Impl {
  int64_t data_version = 0, total_changes = 0;  // of the connection when it was read
  std::string mesh_checksum;
  Mesh mesh;
  // The whole mesh; its objects' faces only (amodal masks); everything else (walls, floors:
  // what stands between two objects for occlusion).
  std::unique_ptr<RaycastScene> full, objects_only, structure_only;
  std::vector<int32_t> face_object;     // full-mesh face → object index, −1
  std::vector<int32_t> subface_object;  // objects-only face → object index
  std::vector<int32_t> face_room;       // full-mesh face → room index, −1
  std::vector<StructureClass> face_stuff;  // full-mesh face → its structure class
  std::vector<uint8_t> other_stuff;        // structure_only face → its structure class
  struct Object {
    int64_t id;
    std::string cls;
    std::optional<Eigen::Vector3d> centre;
    std::vector<uint32_t> faces;
    Eigen::AlignedBox3d box;  // of its faces; empty without faces
  };
  std::vector<Object> objects;
  std::map<int64_t, int32_t> object_index;
  struct Room {
    int64_t id;
    std::optional<Eigen::Vector3d> centre;
  };
  std::vector<Room> rooms;
  std::list<std::pair<std::string, std::unique_ptr<View>>> cache;  // most recent first
  // Scratch of GetView, kept between views: a 2048 × 1024 panorama's casts fill 60 MB, and
  // fresh buffers cost their page faults on every camera.
  std::vector<RayHit> first, hits;
  std::vector<uint32_t> offsets;
  std::vector<float> amodal_t;
};

namespace {

std::optional<Eigen::Vector3d> Centre(db::Statement& s, int first) {
  if (s.IsNull(first) || s.IsNull(first + 1) || s.IsNull(first + 2)) return std::nullopt;
  return Eigen::Vector3d(s.Double(first), s.Double(first + 1), s.Double(first + 2));
}

// The ray of the camera's pixel p (row-major), world frame, from the camera's centre.
Ray PixelRay(const CameraSpec& c, const Eigen::Matrix3d& rotation, size_t p) {
  const double x = static_cast<double>(p % c.width) + 0.5;
  const double y = static_cast<double>(p / c.width) + 0.5;
  Ray r;
  r.origin = c.world_from_camera.position.cast<float>();
  r.direction = (rotation * (c.panorama ? c.Panorama().PixelToRay(x, y)
                                        : c.Pinhole().PixelToRay(x, y))).cast<float>();
  return r;
}

}  // namespace

SceneQuery::SceneQuery(db::Database& db) : db_(db) { Refresh(); }

void SceneQuery::Refresh() {
  const int64_t version = db_.DataVersion(), changes = db_.TotalChanges();
  if (impl_ && impl_->data_version == version && impl_->total_changes == changes) return;
  auto next = std::make_unique<Impl>();
  Impl& m = *next;
  m.data_version = version;
  m.total_changes = changes;
  // The mesh and its Embree scene, the costly part, are kept while the stored checksum is the
  // same; objects, faces and rooms are read again.
  m.mesh_checksum = db::StoredMeshChecksum(db_);  // fails naming the file when there is none
  if (impl_ && impl_->mesh_checksum == m.mesh_checksum) {
    m.mesh = std::move(impl_->mesh);
    m.full = std::move(impl_->full);
  } else {
    m.mesh = db::ReadMesh(db_);
    if (m.mesh.NumFaces() == 0) Fail(db_.path(), ": the mesh has no faces");
    m.full = std::make_unique<RaycastScene>(m.mesh);
  }
  {
    db::Statement s = db_.Prepare(sql::kQueryObjects);
    while (s.Step()) {
      m.object_index[s.Int(0)] = static_cast<int32_t>(m.objects.size());
      m.objects.push_back({s.Int(0), s.Text(1), Centre(s, 2), {}, {}});
    }
    db::Statement r = db_.Prepare(sql::kQueryRooms);
    while (r.Step()) m.rooms.push_back({r.Int(0), Centre(r, 2)});
  }
  m.face_room.assign(m.mesh.NumFaces(), -1);
  {
    std::map<int64_t, int32_t> room_index;
    for (size_t k = 0; k < m.rooms.size(); ++k) room_index[m.rooms[k].id] = static_cast<int32_t>(k);
    for (const auto& [id, faces] : db::ReadRoomFaces(db_)) {
      auto it = room_index.find(id);
      if (it == room_index.end()) continue;
      for (uint32_t f : faces) {
        if (f < m.mesh.NumFaces()) m.face_room[f] = it->second;
      }
    }
  }
  m.face_stuff = db::ReadFaceStructure(db_, m.mesh.NumFaces());
  m.face_object.assign(m.mesh.NumFaces(), -1);
  for (const auto& [id, faces] : db::ReadObjectFaces(db_)) {
    auto it = m.object_index.find(id);
    if (it == m.object_index.end()) continue;
    for (uint32_t f : faces) {
      if (f >= m.mesh.NumFaces()) continue;
      m.face_object[f] = it->second;
      m.objects[it->second].faces.push_back(f);
    }
  }
  for (auto& o : m.objects) o.box = m.mesh.FaceSetExtent(o.faces).box;
  // A second scene of the objects' faces only: the all-hits cast for amodal masks then meets
  // objects and nothing else (walls would multiply the hits per ray).
  std::vector<uint32_t> faces, others;
  for (size_t f = 0; f < m.face_object.size(); ++f) {
    auto& to = m.face_object[f] < 0 ? others : faces;
    for (int k = 0; k < 3; ++k) to.push_back(m.mesh.faces[3 * f + k]);
    if (m.face_object[f] >= 0) m.subface_object.push_back(m.face_object[f]);
    if (m.face_object[f] < 0) m.other_stuff.push_back(static_cast<uint8_t>(m.face_stuff[f]));
  }
  if (!faces.empty()) m.objects_only = std::make_unique<RaycastScene>(m.mesh.vertices, faces);
  if (!others.empty()) {
    m.structure_only = std::make_unique<RaycastScene>(m.mesh.vertices, others);
  }
  impl_ = std::move(next);  // the cache of views goes with the old scene
  ++loads_;
}

SceneQuery::~SceneQuery() = default;

CameraSpec SceneQuery::StoredCamera(int64_t id) { return query::StoredCamera(db_, id); }
CameraSpec SceneQuery::NamedCamera(const std::string& name) {
  return query::NamedCamera(db_, name);
}

const SceneQuery::View& SceneQuery::GetView(const CameraSpec& c) {
  Impl& m = *impl_;
  const std::string key = c.Key();
  for (auto it = m.cache.begin(); it != m.cache.end(); ++it) {
    if (it->first == key) {
      m.cache.splice(m.cache.begin(), m.cache, it);
      return *m.cache.front().second;
    }
  }
  // A full cache gives its least recent view's buffers to the new one (tens of MB a panorama,
  // whose fresh pages cost more than filling them).
  std::unique_ptr<View> v;
  if (m.cache.size() >= std::max<size_t>(1, cache_capacity)) {
    v = std::move(m.cache.back().second);
    m.cache.pop_back();
    v->visibility.clear();
    v->occlusion.clear();
  } else {
    v = std::make_unique<View>();
  }
  v->width = c.width;
  v->height = c.height;
  const size_t n = static_cast<size_t>(c.width) * c.height;
  // Visible: the first hit of the whole mesh.
  std::vector<RayHit>& first = m.first;
  ReserveHuge(&first, n);
  first.resize(n);
  if (c.panorama) {
    m.full->FirstHitsImage(c.world_from_camera, c.Panorama(), first.data());
  } else {
    m.full->FirstHitsImage(c.world_from_camera, c.Pinhole(), first.data());
  }
  ReserveHuge(&v->visible, n);
  v->visible.resize(n);
  ReserveHuge(&v->stuff, n);
  v->stuff.resize(n);
  v->room_seen.assign(m.rooms.size(), 0);
  {
    tbb::combinable<std::vector<char>> rooms_seen(
        [&] { return std::vector<char>(m.rooms.size(), 0); });
    tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 16384), [&](const auto& r) {
      std::vector<char>& seen = rooms_seen.local();
      for (size_t p = r.begin(); p != r.end(); ++p) {
        const uint32_t f = first[p].face;
        v->visible[p] = f == kInvalidFace ? -1 : m.face_object[f];
        v->stuff[p] = f == kInvalidFace || v->visible[p] >= 0
                          ? 0
                          : static_cast<uint8_t>(m.face_stuff[f]);
        if (f != kInvalidFace && m.face_room[f] >= 0) seen[m.face_room[f]] = 1;
      }
    });
    rooms_seen.combine_each([&](const std::vector<char>& seen) {
      for (size_t k = 0; k < seen.size(); ++k) v->room_seen[k] |= seen[k];
    });
  }
  // Amodal: every object the ray meets, nearest first (faces come sorted by distance).
  std::vector<uint32_t>& offsets = m.offsets;
  std::vector<RayHit>& hits = m.hits;
  if (m.objects_only) {
    if (c.panorama) {
      m.objects_only->AllHitsImage(c.world_from_camera, c.Panorama(), &offsets, &hits);
    } else {
      m.objects_only->AllHitsImage(c.world_from_camera, c.Pinhole(), &offsets, &hits);
    }
  } else {
    offsets.assign(n + 1, 0);
  }
  const size_t no = m.objects.size();
  std::vector<int64_t> amodal_count(no, 0), visible_count(no, 0);
  std::vector<int> x0(no, c.width), y0(no, c.height), x1(no, -1), y1(no, -1);
  std::unordered_map<uint64_t, int64_t> occ;  // occluder << 32 | occludee → pixels
  // Per pixel, the objects its ray meets, nearest first, each once (a ray meets an object's
  // front and back): counted per pixel, then written, both in parallel over rows.
  ReserveHuge(&v->offsets, n + 1);
  v->offsets.assign(n + 1, 0);
  auto unique_objects = [&](size_t p, int32_t* out, float* out_t) {
    int32_t k = 0;
    for (uint32_t h = offsets[p]; h < offsets[p + 1]; ++h) {
      const int32_t o = m.subface_object[hits[h].face];
      bool seen_before = false;
      for (uint32_t j = offsets[p]; j < h && !seen_before; ++j) {
        seen_before = m.subface_object[hits[j].face] == o;
      }
      if (seen_before) continue;
      if (out) out[k] = o, out_t[k] = hits[h].t;
      ++k;
    }
    return k;
  };
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const auto& r) {
    for (size_t p = r.begin(); p != r.end(); ++p) {
      v->offsets[p + 1] = static_cast<uint32_t>(unique_objects(p, nullptr, nullptr));
    }
  });
  for (size_t p = 0; p < n; ++p) v->offsets[p + 1] += v->offsets[p];
  ReserveHuge(&v->amodal, v->offsets[n]);
  v->amodal.resize(v->offsets[n]);
  std::vector<float>& amodal_t = m.amodal_t;  // per v->amodal entry: where its ray first meets it
  ReserveHuge(&amodal_t, v->offsets[n]);
  amodal_t.resize(v->offsets[n]);
  tbb::parallel_for(tbb::blocked_range<size_t>(0, n, 4096), [&](const auto& r) {
    for (size_t p = r.begin(); p != r.end(); ++p) {
      unique_objects(p, v->amodal.data() + v->offsets[p], amodal_t.data() + v->offsets[p]);
    }
  });
  // Occlusion: a hides b at a pixel when a is what the camera sees there (the first hit of the
  // whole mesh, walls included) and b is the next thing behind it, no wall or floor between
  // them: the first hit of the structure beyond a's surface must be farther than b. Objects
  // behind a wall, and pairs a third object or a wall hides, count nothing (docs/QUERY.md).
  std::vector<size_t> behind;  // pixels whose visible object has another behind it
  std::vector<Ray> onward;
  const Eigen::Matrix3d rotation = c.world_from_camera.rotation.toRotationMatrix();
  for (size_t p = 0; p < n; ++p) {
    const int32_t o = v->visible[p];
    if (o < 0 || v->offsets[p + 1] - v->offsets[p] < 2) continue;
    behind.push_back(p);
    Ray r = PixelRay(c, rotation, p);
    r.tnear = first[p].t;
    onward.push_back(r);
  }
  std::vector<RayHit> wall(onward.size());
  if (m.structure_only && !onward.empty()) {
    m.structure_only->FirstHits(onward.data(), onward.size(), wall.data());
  }
  for (size_t k = 0; k < behind.size(); ++k) {
    const size_t p = behind[k];
    const int32_t o = v->visible[p];
    bool past = false;  // past the visible object in the pixel's list
    for (uint32_t e = v->offsets[p]; e < v->offsets[p + 1]; ++e) {
      if (v->amodal[e] == o) {
        past = true;
        continue;
      }
      if (!past || amodal_t[e] >= wall[k].t) continue;
      ++occ[(static_cast<uint64_t>(o) << 32) | static_cast<uint32_t>(v->amodal[e])];
    }
  }
  // Per object: amodal and visible pixels and the visible box, counted per thread over rows.
  struct Counts {
    std::vector<int64_t> amodal, visible;
    std::vector<int> x0, y0, x1, y1;
  };
  tbb::combinable<Counts> counts([&] {
    return Counts{std::vector<int64_t>(no, 0), std::vector<int64_t>(no, 0),
                  std::vector<int>(no, c.width), std::vector<int>(no, c.height),
                  std::vector<int>(no, -1), std::vector<int>(no, -1)};
  });
  tbb::parallel_for(tbb::blocked_range<int>(0, c.height, 16), [&](const auto& rows) {
    Counts& k = counts.local();
    for (int y = rows.begin(); y != rows.end(); ++y) {
      for (int x = 0; x < c.width; ++x) {
        const size_t p = static_cast<size_t>(y) * c.width + x;
        for (uint32_t e = v->offsets[p]; e < v->offsets[p + 1]; ++e) ++k.amodal[v->amodal[e]];
        const int32_t o = v->visible[p];
        if (o < 0) continue;
        ++k.visible[o];
        k.x0[o] = std::min(k.x0[o], x), k.y0[o] = std::min(k.y0[o], y);
        k.x1[o] = std::max(k.x1[o], x), k.y1[o] = std::max(k.y1[o], y);
      }
    }
  });
  counts.combine_each([&](const Counts& k) {
    for (size_t o = 0; o < no; ++o) {
      amodal_count[o] += k.amodal[o], visible_count[o] += k.visible[o];
      x0[o] = std::min(x0[o], k.x0[o]), y0[o] = std::min(y0[o], k.y0[o]);
      x1[o] = std::max(x1[o], k.x1[o]), y1[o] = std::max(y1[o], k.y1[o]);
    }
  });
  v->object_seen.assign(no, 0);
  for (size_t o = 0; o < no; ++o) {
    if (amodal_count[o] == 0) continue;
    v->object_seen[o] = visible_count[o] > 0;
    VisibilityRow r;
    r.object_id = m.objects[o].id;
    r.cls = m.objects[o].cls;
    r.visible_pixels = visible_count[o];
    r.amodal_pixels = amodal_count[o];
    r.occluded_fraction = 1.0 - static_cast<double>(visible_count[o]) / amodal_count[o];
    if (visible_count[o] > 0) {
      r.bbox_x = x0[o], r.bbox_y = y0[o], r.bbox_w = x1[o] - x0[o] + 1,
      r.bbox_h = y1[o] - y0[o] + 1;
    }
    if (!c.panorama) {
      // Share of the surface (by area, at face centroids) outside the image or behind the camera.
      const PinholeModel model = c.Pinhole();
      double out = 0, all = 0;
      for (uint32_t f : m.objects[o].faces) {
        const double a = m.mesh.FaceArea(f);
        Eigen::Vector2d px;
        const Eigen::Vector3d q = c.world_from_camera.ToCamera(m.mesh.FaceCentroid(f));
        const bool inside = q.z() > 0 && model.Project(q, &px) && px.x() >= 0 && px.y() >= 0 &&
                            px.x() < c.width && px.y() < c.height;
        all += a;
        if (!inside) out += a;
      }
      r.truncated_fraction = all > 0 ? out / all : 0.0;
    } else {
      r.truncated_fraction = 0.0;  // a panorama sees every direction
    }
    v->visibility.push_back(std::move(r));
  }
  for (const auto& [key_pair, pixels] : occ) {
    const int32_t a = static_cast<int32_t>(key_pair >> 32),
                  b = static_cast<int32_t>(key_pair & 0xffffffffu);
    v->occlusion.push_back(
        {m.objects[a].id, m.objects[b].id, pixels, static_cast<double>(pixels) / amodal_count[b]});
  }
  std::sort(v->occlusion.begin(), v->occlusion.end(), [](const auto& p, const auto& q) {
    return std::tie(p.occludee, p.occluder) < std::tie(q.occludee, q.occluder);
  });
  m.cache.emplace_front(key, std::move(v));
  while (m.cache.size() > std::max<size_t>(1, cache_capacity)) m.cache.pop_back();
  return *m.cache.front().second;
}

const std::vector<VisibilityRow>& SceneQuery::Visibility(const CameraSpec& c) {
  Refresh();
  return GetView(c).visibility;
}

const std::vector<OcclusionRow>& SceneQuery::Occlusion(const CameraSpec& c) {
  Refresh();
  return GetView(c).occlusion;
}

Rle SceneQuery::Mask(const CameraSpec& c, int64_t object_id, MaskKind kind) {
  Refresh();
  auto it = impl_->object_index.find(object_id);
  if (it == impl_->object_index.end()) Fail("object ", object_id, ": no object with this id");
  const int32_t o = it->second;
  const View& v = GetView(c);
  const size_t n = static_cast<size_t>(v.width) * v.height;
  std::vector<uint8_t> mask(n, 0);
  for (size_t p = 0; p < n; ++p) {
    const bool vis = v.visible[p] == o;
    bool amo = false;
    for (uint32_t k = v.offsets[p]; k < v.offsets[p + 1] && !amo; ++k) amo = v.amodal[k] == o;
    mask[p] = kind == MaskKind::kVisible ? vis : kind == MaskKind::kAmodal ? amo : (amo && !vis);
  }
  return EncodeMask(mask.data(), v.height, v.width);
}

std::vector<StuffRow> SceneQuery::Stuff(const CameraSpec& c, bool amodal) {
  Refresh();
  const View& v = GetView(c);
  const size_t n = static_cast<size_t>(v.width) * v.height;
  // Amodal: behind an object, the class of the first face beyond it that is no object's.
  std::vector<uint8_t> behind;
  if (amodal) {
    behind = v.stuff;
    std::vector<size_t> pixels;
    std::vector<Ray> rays;
    const Eigen::Matrix3d rotation = c.world_from_camera.rotation.toRotationMatrix();
    for (size_t p = 0; p < n; ++p) {
      if (v.visible[p] < 0) continue;
      pixels.push_back(p);
      rays.push_back(PixelRay(c, rotation, p));
    }
    std::vector<RayHit> hits(rays.size());
    if (impl_->structure_only && !rays.empty()) {
      impl_->structure_only->FirstHits(rays.data(), rays.size(), hits.data());
    }
    for (size_t k = 0; k < pixels.size(); ++k) {
      behind[pixels[k]] = hits[k].face == kInvalidFace ? 0 : impl_->other_stuff[hits[k].face];
    }
  }
  std::vector<StuffRow> out;
  std::vector<uint8_t> mask(n);
  for (int k = 1; k < kStructureClasses; ++k) {
    int64_t pixels = 0, amodal_pixels = 0;
    for (size_t p = 0; p < n; ++p) {
      mask[p] = v.stuff[p] == k;
      pixels += mask[p];
      if (amodal) amodal_pixels += behind[p] == k;
    }
    if (pixels == 0) continue;  // a class seen nowhere: only behind objects
    StuffRow row;
    row.cls = StructureClassName(static_cast<StructureClass>(k));
    row.pixels = pixels;
    row.mask = EncodeMask(mask.data(), v.height, v.width);
    row.mask.BoundingBox(&row.bbox_x, &row.bbox_y, &row.bbox_w, &row.bbox_h);
    if (amodal) {
      for (size_t p = 0; p < n; ++p) mask[p] = behind[p] == k;
      row.amodal_pixels = amodal_pixels;
      row.amodal_mask = EncodeMask(mask.data(), v.height, v.width);
    }
    out.push_back(std::move(row));
  }
  return out;
}

std::vector<SpatialRow> SceneQuery::SpatialOrder(const CameraSpec& c, Scope scope) {
  Refresh();
  const View* view = scope == Scope::kSeen ? &GetView(c) : nullptr;
  // Camera-frame centres of the nodes in scope.
  struct Seen {
    int64_t id;
    Eigen::Vector3d cam, world;
    const Eigen::AlignedBox3d* box;  // objects: their faces' box; rooms: none
  };
  const double m = spatial_margin;
  auto relate = [&](const char* kind, const std::vector<Seen>& s, std::vector<SpatialRow>* out) {
    for (size_t i = 0; i < s.size(); ++i) {
      for (size_t j = i + 1; j < s.size(); ++j) {
        const Seen& a = s[i];
        const Seen& b = s[j];
        SpatialRow r{kind, a.id, b.id, "", "", ""};
        double dh, dd;  // a − b, m
        if (c.panorama) {
          // Longitude (positive to the right of the centre column); the offset is the arc at
          // the nearer centre's horizontal range.
          const double la = std::atan2(a.cam.x(), a.cam.z()), lb = std::atan2(b.cam.x(), b.cam.z());
          double d = la - lb;
          while (d > M_PI) d -= 2 * M_PI;
          while (d <= -M_PI) d += 2 * M_PI;
          const double range =
              std::min(std::hypot(a.cam.x(), a.cam.z()), std::hypot(b.cam.x(), b.cam.z()));
          dh = d * range;
          dd = a.cam.norm() - b.cam.norm();
        } else {
          dh = a.cam.x() - b.cam.x();
          dd = a.cam.z() - b.cam.z();
        }
        if (std::abs(dh) >= m) r.horizontal = dh < 0 ? "left" : "right";
        if (std::abs(dd) >= m) r.depth = dd < 0 ? "front" : "behind";
        // Above and below only where one is over the other: objects whose plan footprints
        // (their boxes in x and y) overlap. Two things side by side on the floor are neither.
        const bool over =
            !a.box || !b.box ||
            (!a.box->isEmpty() && !b.box->isEmpty() &&
             a.box->min().x() < b.box->max().x() && b.box->min().x() < a.box->max().x() &&
             a.box->min().y() < b.box->max().y() && b.box->min().y() < a.box->max().y());
        const double up = a.world.z() - b.world.z();
        if (over && std::abs(up) >= m) r.vertical = up > 0 ? "above" : "below";
        r.horizontal_m = std::abs(dh), r.depth_m = std::abs(dd), r.vertical_m = std::abs(up);
        out->push_back(std::move(r));
      }
    }
  };
  std::vector<Seen> objects, rooms;
  for (size_t k = 0; k < impl_->objects.size(); ++k) {
    const auto& o = impl_->objects[k];
    if (!o.centre || (view && !view->object_seen[k])) continue;
    objects.push_back({o.id, c.world_from_camera.ToCamera(*o.centre), *o.centre, &o.box});
  }
  for (size_t k = 0; k < impl_->rooms.size(); ++k) {
    const auto& r = impl_->rooms[k];
    if (!r.centre || (view && !view->room_seen[k])) continue;
    rooms.push_back({r.id, c.world_from_camera.ToCamera(*r.centre), *r.centre, nullptr});
  }
  std::vector<SpatialRow> out;
  out.reserve(objects.size() * objects.size() / 2 + rooms.size() * rooms.size() / 2);
  relate("object", objects, &out);
  relate("room", rooms, &out);
  return out;
}

const std::vector<std::pair<std::string, std::string>>& SceneQuery::Predicates() {
  static const std::vector<std::pair<std::string, std::string>> p = {
      {"left of", "right of"},     {"right of", "left of"},        {"in front of", "behind"},
      {"behind", "in front of"},   {"above", "below"},             {"below", "above"},
      {"occludes", "occluded by"}, {"occluded by", "occludes"},    {"in same room", "in same room"},
      {"larger than", "smaller than"}, {"smaller than", "larger than"}, {"on", "supports"},
      {"supports", "on"},          {"inside", "contains"},         {"contains", "inside"}};
  return p;
}

std::vector<RelationRow> SceneQuery::SpatialRelation(const CameraSpec& c, Scope scope) {
  Refresh();
  std::vector<RelationRow> out;
  auto both = [&](int64_t a, const char* p, const char* inverse, int64_t b,
                  std::optional<double> value) {
    out.push_back({a, p, b, value});
    out.push_back({b, inverse, a, value});
  };
  for (const SpatialRow& r : SpatialOrder(c, scope)) {
    if (r.kind != "object") continue;
    if (r.horizontal == "left") both(r.a, "left of", "right of", r.b, r.horizontal_m);
    if (r.horizontal == "right") both(r.a, "right of", "left of", r.b, r.horizontal_m);
    if (r.depth == "front") both(r.a, "in front of", "behind", r.b, r.depth_m);
    if (r.depth == "behind") both(r.a, "behind", "in front of", r.b, r.depth_m);
    if (r.vertical == "above") both(r.a, "above", "below", r.b, r.vertical_m);
    if (r.vertical == "below") both(r.a, "below", "above", r.b, r.vertical_m);
  }
  const View& v = GetView(c);
  const Impl& m = *impl_;
  auto in_scope = [&](int64_t id) {
    const auto it = m.object_index.find(id);
    return it != m.object_index.end() && (scope == Scope::kAll || v.object_seen[it->second]);
  };
  for (const OcclusionRow& r : v.occlusion) {
    if (in_scope(r.occluder) && in_scope(r.occludee)) {
      both(r.occluder, "occludes", "occluded by", r.occludee, r.fraction);
    }
  }
  // The stored relations of the pairs in scope, by the pair table's key (a < b).
  std::vector<char> wanted(m.objects.size());
  for (size_t k = 0; k < m.objects.size(); ++k) wanted[k] = in_scope(m.objects[k].id);
  db::Statement s = db_.Prepare(sql::kQueryObjectPairs);
  for (size_t k = 0; k < m.objects.size(); ++k) {
    if (!wanted[k]) continue;
    const int64_t a = m.objects[k].id;
    s.Reset();
    s.BindAll(a);
    while (s.Step()) {
      const int64_t b = s.Int(0);
      const auto it = m.object_index.find(b);
      if (it == m.object_index.end() || !wanted[it->second]) continue;
      if (!s.IsNull(1)) both(a, "in same room", "in same room", b, std::nullopt);
      const std::optional<double> ratio = s.OptDouble(2);
      if (ratio && *ratio > 1) {
        out.push_back({a, "larger than", b, ratio}), out.push_back({b, "smaller than", a, 1 / *ratio});
      } else if (ratio && *ratio < 1 && *ratio > 0) {
        out.push_back({a, "smaller than", b, ratio}), out.push_back({b, "larger than", a, 1 / *ratio});
      }
      const std::string support = s.IsNull(3) ? "" : s.Text(3);
      if (support == "a_on_b") both(a, "on", "supports", b, s.OptDouble(4));
      if (support == "b_on_a") both(b, "on", "supports", a, s.OptDouble(4));
      const std::string containment = s.IsNull(5) ? "" : s.Text(5);
      if (containment == "a_in_b") both(a, "inside", "contains", b, std::nullopt);
      if (containment == "b_in_a") both(b, "inside", "contains", a, std::nullopt);
    }
  }
  std::map<std::string, size_t> order;
  for (const auto& [p, inverse] : Predicates()) order.emplace(p, order.size());
  std::stable_sort(out.begin(), out.end(), [&](const RelationRow& x, const RelationRow& y) {
    return std::make_tuple(x.subject, x.object, order[x.predicate]) <
           std::make_tuple(y.subject, y.object, order[y.predicate]);
  });
  return out;
}

}  // namespace sg3d::query
