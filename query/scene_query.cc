#include "query/scene_query.h"

#include <tbb/blocked_range.h>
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

namespace sg3d::query {

struct SceneQuery::View {
  int width = 0, height = 0;
  std::vector<int32_t> visible;   // object index of each pixel's first hit, −1 for none
  std::vector<uint32_t> offsets;  // per pixel: objects the ray meets, nearest first
  std::vector<int32_t> amodal;
  std::vector<VisibilityRow> visibility;
  std::vector<OcclusionRow> occlusion;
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
  auto v = std::make_unique<View>();
  v->width = c.width;
  v->height = c.height;
  const size_t n = static_cast<size_t>(c.width) * c.height;
  // Visible: the first hit of the whole mesh.
  std::vector<RayHit>& first = m.first;
  first.resize(n);
  if (c.panorama) {
    m.full->FirstHitsImage(c.world_from_camera, c.Panorama(), first.data());
  } else {
    m.full->FirstHitsImage(c.world_from_camera, c.Pinhole(), first.data());
  }
  v->visible.resize(n);
  for (size_t p = 0; p < n; ++p) {
    v->visible[p] = first[p].face == kInvalidFace ? -1 : m.face_object[first[p].face];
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
  v->amodal.resize(v->offsets[n]);
  std::vector<float>& amodal_t = m.amodal_t;  // per v->amodal entry: where its ray first meets it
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
    const double x = static_cast<double>(p % c.width) + 0.5;
    const double y = static_cast<double>(p / c.width) + 0.5;
    Ray r;
    r.origin = c.world_from_camera.position.cast<float>();
    r.direction = (rotation * (c.panorama ? c.Panorama().PixelToRay(x, y)
                                          : c.Pinhole().PixelToRay(x, y))).cast<float>();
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
  for (size_t p = 0; p < n; ++p) {
    for (uint32_t e = v->offsets[p]; e < v->offsets[p + 1]; ++e) ++amodal_count[v->amodal[e]];
    const int32_t o = v->visible[p];
    if (o >= 0) {
      ++visible_count[o];
      const int x = static_cast<int>(p % c.width), y = static_cast<int>(p / c.width);
      x0[o] = std::min(x0[o], x), y0[o] = std::min(y0[o], y);
      x1[o] = std::max(x1[o], x), y1[o] = std::max(y1[o], y);
    }
  }
  for (size_t o = 0; o < no; ++o) {
    if (amodal_count[o] == 0) continue;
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

std::vector<SpatialRow> SceneQuery::SpatialOrder(const CameraSpec& c) {
  Refresh();
  // Camera-frame centres of what the camera sees.
  struct Seen {
    int64_t id;
    Eigen::Vector3d cam, world;
    const Eigen::AlignedBox3d* box;  // objects: their faces' box; rooms: none
  };
  auto seen = [&](int64_t id, const Eigen::Vector3d& w, const Eigen::AlignedBox3d* box,
                  std::vector<Seen>* out) {
    const Eigen::Vector3d q = c.world_from_camera.ToCamera(w);
    if (!c.panorama) {
      Eigen::Vector2d px;
      if (q.z() <= 0 || !c.Pinhole().Project(q, &px) || px.x() < 0 || px.y() < 0 ||
          px.x() >= c.width || px.y() >= c.height) {
        return;
      }
    }
    out->push_back({id, q, w, box});
  };
  const double m = spatial_margin;
  auto relate = [&](const char* kind, const std::vector<Seen>& s, std::vector<SpatialRow>* out) {
    for (size_t i = 0; i < s.size(); ++i) {
      for (size_t j = i + 1; j < s.size(); ++j) {
        const Seen& a = s[i];
        const Seen& b = s[j];
        SpatialRow r{kind, a.id, b.id, "", "", ""};
        if (c.panorama) {
          // Longitude (positive to the right of the centre column); the margin is the arc at
          // the nearer centre's horizontal range.
          const double la = std::atan2(a.cam.x(), a.cam.z()), lb = std::atan2(b.cam.x(), b.cam.z());
          double d = la - lb;
          while (d > M_PI) d -= 2 * M_PI;
          while (d <= -M_PI) d += 2 * M_PI;
          const double range =
              std::min(std::hypot(a.cam.x(), a.cam.z()), std::hypot(b.cam.x(), b.cam.z()));
          if (std::abs(d) * range >= m) r.horizontal = d < 0 ? "left" : "right";
          const double da = a.cam.norm(), db = b.cam.norm();
          if (std::abs(da - db) >= m) r.depth = da < db ? "front" : "behind";
        } else {
          const double dx = a.cam.x() - b.cam.x(), dz = a.cam.z() - b.cam.z();
          if (std::abs(dx) >= m) r.horizontal = dx < 0 ? "left" : "right";
          if (std::abs(dz) >= m) r.depth = dz < 0 ? "front" : "behind";
        }
        // Above and below only where one is over the other: objects whose plan footprints
        // (their boxes in x and y) overlap. Two things side by side on the floor are neither.
        const bool over =
            !a.box || !b.box ||
            (!a.box->isEmpty() && !b.box->isEmpty() &&
             a.box->min().x() < b.box->max().x() && b.box->min().x() < a.box->max().x() &&
             a.box->min().y() < b.box->max().y() && b.box->min().y() < a.box->max().y());
        const double up = a.world.z() - b.world.z();
        if (over && std::abs(up) >= m) r.vertical = up > 0 ? "above" : "below";
        out->push_back(std::move(r));
      }
    }
  };
  std::vector<Seen> objects, rooms;
  for (const auto& o : impl_->objects) {
    if (o.centre) seen(o.id, *o.centre, &o.box, &objects);
  }
  for (const auto& r : impl_->rooms) {
    if (r.centre) seen(r.id, *r.centre, nullptr, &rooms);
  }
  std::vector<SpatialRow> out;
  out.reserve(objects.size() * objects.size() / 2 + rooms.size() * rooms.size() / 2);
  relate("object", objects, &out);
  relate("room", rooms, &out);
  return out;
}

}  // namespace sg3d::query
