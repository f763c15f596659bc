#include "raycast/raycast_scene.h"

#include <embree3/rtcore.h>
#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <memory>
#include <mutex>
#include <string>

#include "util/error.h"
#include "util/huge_pages.h"

namespace sg3d {
namespace {

constexpr int kPacket = 16;

void OnEmbreeError(void* user, RTCError code, const char* message) {
  auto* last = static_cast<std::string*>(user);
  *last = "Embree error " + std::to_string(static_cast<int>(code)) + ": " +
          (message ? message : "(no message)");
}

// Extended intersect context for the all-hits query: the filter records each hit of a ray
// and rejects it, so traversal goes on to the next one.
struct CollectContext {
  RTCIntersectContext context;  // must stay first: Embree hands the filter this pointer
  std::vector<RayHit>* lanes;   // kPacket per-lane hit lists
};

void CollectFilter(const RTCFilterFunctionNArguments* args) {
  auto* ctx = reinterpret_cast<CollectContext*>(args->context);
  for (unsigned i = 0; i < args->N; ++i) {
    if (args->valid[i] == 0) continue;
    const unsigned lane = RTCRayN_id(args->ray, args->N, i);
    RayHit h;
    h.t = RTCRayN_tfar(args->ray, args->N, i);
    h.face = RTCHitN_primID(args->hit, args->N, i);
    h.u = RTCHitN_u(args->hit, args->N, i);
    h.v = RTCHitN_v(args->hit, args->N, i);
    ctx->lanes[lane].push_back(h);
    args->valid[i] = 0;  // reject: keep looking
  }
}

void FillPacket(const Ray* rays, size_t begin, size_t count, RTCRayHit16* rh, int* valid) {
  for (int k = 0; k < kPacket; ++k) {
    if (static_cast<size_t>(k) < count) {
      const Ray& r = rays[begin + k];
      valid[k] = -1;
      rh->ray.org_x[k] = r.origin.x();
      rh->ray.org_y[k] = r.origin.y();
      rh->ray.org_z[k] = r.origin.z();
      rh->ray.dir_x[k] = r.direction.x();
      rh->ray.dir_y[k] = r.direction.y();
      rh->ray.dir_z[k] = r.direction.z();
      rh->ray.tnear[k] = r.tnear;
      rh->ray.tfar[k] = r.tfar;
    } else {
      valid[k] = 0;
      rh->ray.org_x[k] = rh->ray.org_y[k] = rh->ray.org_z[k] = 0.f;
      rh->ray.dir_x[k] = rh->ray.dir_y[k] = 0.f;
      rh->ray.dir_z[k] = 1.f;
      rh->ray.tnear[k] = 0.f;
      rh->ray.tfar[k] = -1.f;
    }
    rh->ray.time[k] = 0.f;
    rh->ray.mask[k] = 0xFFFFFFFFu;  // Debian's Embree honours ray masks: 0 would hit nothing
    rh->ray.id[k] = static_cast<unsigned>(k);
    rh->ray.flags[k] = 0;
    rh->hit.geomID[k] = RTC_INVALID_GEOMETRY_ID;
    rh->hit.primID[k] = RTC_INVALID_GEOMETRY_ID;
    rh->hit.instID[0][k] = RTC_INVALID_GEOMETRY_ID;
  }
}

// Lane k of a traced packet as a RayHit (a miss has face kInvalidFace, t infinite).
RayHit HitOf(const RTCRayHit16& rh, int k) {
  if (rh.hit.geomID[k] == RTC_INVALID_GEOMETRY_ID) return RayHit{};
  return RayHit{rh.ray.tfar[k], rh.hit.primID[k], rh.hit.u[k], rh.hit.v[k]};
}

// Four directions a hair off `d` (RecastMisses's rule): offsets of kJitter radians (0.1 mm at
// 10 m) along two directions orthogonal to it, far above float rounding (1e-7) and far below a
// pixel (1e-3 at 2048 px). Empty if d is zero.
std::vector<Eigen::Vector3f> JitteredDirections(const Eigen::Vector3f& d) {
  constexpr float kJitter = 1e-5f;
  const float len = d.norm();
  if (!(len > 0)) return {};
  const Eigen::Vector3f a =
      (std::abs(d.x()) < 0.9f * len ? Eigen::Vector3f::UnitX() : Eigen::Vector3f::UnitY())
          .cross(d)
          .normalized();
  const Eigen::Vector3f b = d.cross(a).normalized();
  const float e = kJitter * len;
  return {d + e * a, d - e * a, d + e * b, d - e * b};
}

void FillRay(const Ray& ray, const Eigen::Vector3f& dir, unsigned id, RTCRayHit* rh) {
  rh->ray.org_x = ray.origin.x();
  rh->ray.org_y = ray.origin.y();
  rh->ray.org_z = ray.origin.z();
  rh->ray.dir_x = dir.x();
  rh->ray.dir_y = dir.y();
  rh->ray.dir_z = dir.z();
  rh->ray.tnear = ray.tnear;
  rh->ray.tfar = ray.tfar;
  rh->ray.time = 0.f;
  rh->ray.mask = 0xFFFFFFFFu;
  rh->ray.id = id;
  rh->ray.flags = 0;
  rh->hit.geomID = rh->hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh->hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
}

// The nearest hit of the rays a hair off `ray`; a miss if none hits.
RayHit JitteredHit(RTCScene scene, const Ray& ray) {
  RayHit best;
  for (const Eigen::Vector3f& dir : JitteredDirections(ray.direction)) {
    RTCIntersectContext context;
    rtcInitIntersectContext(&context);
    alignas(16) RTCRayHit rh;
    FillRay(ray, dir, 0, &rh);
    rtcIntersect1(scene, &context, &rh);
    if (rh.hit.geomID != RTC_INVALID_GEOMETRY_ID && rh.ray.tfar < best.t) {
      best = RayHit{rh.ray.tfar, rh.hit.primID, rh.hit.u, rh.hit.v};
    }
  }
  return best;
}

// Misses of a traced packet that another lane of it hit around are cast again a hair off
// (JitteredHit): even the watertight test lets a few rays through a vertex where float
// rounding puts the vertex a hair off the ray (0.2 % of a depth-made mesh's pixel rays). A packet
// whose rays all miss looks at open space and costs nothing more.
void RecastMisses(RTCScene scene, const Ray* rays, int count, RayHit* lane_hits) {
  bool any_hit = false, any_miss = false;
  for (int k = 0; k < count; ++k) (lane_hits[k].face == kInvalidFace ? any_miss : any_hit) = true;
  if (!any_hit || !any_miss) return;
  for (int k = 0; k < count; ++k) {
    if (lane_hits[k].face == kInvalidFace) lane_hits[k] = JitteredHit(scene, rays[k]);
  }
}

// Every hit of a packet of `count` rays into lanes[0..count), each sorted by t with one entry
// per face; a ray with no hit where another of the packet has some may have slipped through a
// vertex (RecastMisses): the first of the rays a hair off that hits anything stands in.
void CollectPacket(RTCScene scene, const Ray* rays, int count, bool coherent,
                   std::vector<RayHit>* lanes) {
  CollectContext ctx;
  alignas(64) RTCRayHit16 rh;
  alignas(64) int valid[kPacket];
  for (int k = 0; k < kPacket; ++k) lanes[k].clear();
  rtcInitIntersectContext(&ctx.context);
  if (coherent) ctx.context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
  ctx.context.filter = CollectFilter;
  ctx.lanes = lanes;
  FillPacket(rays, 0, static_cast<size_t>(count), &rh, valid);
  rtcIntersect16(valid, scene, &ctx.context, &rh);
  const bool any_hit = std::any_of(lanes, lanes + count, [](const auto& l) { return !l.empty(); });
  for (int k = 0; any_hit && k < count; ++k) {
    if (!lanes[k].empty()) continue;
    for (const Eigen::Vector3f& dir : JitteredDirections(rays[k].direction)) {
      alignas(16) RTCRayHit one;
      FillRay(rays[k], dir, static_cast<unsigned>(k), &one);
      rtcIntersect1(scene, &ctx.context, &one);
      if (!lanes[k].empty()) break;
    }
  }
  for (int k = 0; k < count; ++k) {
    auto& list = lanes[k];
    std::sort(list.begin(), list.end(), [](const RayHit& a, const RayHit& b) {
      return a.t < b.t || (a.t == b.t && a.face < b.face);
    });
    // A face reached twice (BVH leaves may share references) counts once.
    list.erase(std::unique(list.begin(), list.end(),
                           [](const RayHit& a, const RayHit& b) { return a.face == b.face; }),
               list.end());
  }
}

// Camera-frame unit directions through pixel centres, separable per row and column so that
// a whole image costs a few multiplications per pixel (no trigonometry in the inner loop).
class PixelDirections {
 public:
  explicit PixelDirections(const CameraModel& camera) {
    if (!camera.is_pinhole()) {
      const EquirectangularModel& m = camera.equirectangular();
      kind_ = kEquirect;
      col_a_.resize(m.width());
      col_b_.resize(m.width());
      row_a_.resize(m.height());
      row_b_.resize(m.height());
      for (int x = 0; x < m.width(); ++x) {
        const double lon = 2.0 * M_PI * (x + 0.5) / m.width() - M_PI;
        col_a_[x] = static_cast<float>(std::sin(lon));
        col_b_[x] = static_cast<float>(std::cos(lon));
      }
      for (int y = 0; y < m.height(); ++y) {
        const double lat = M_PI / 2.0 - M_PI * (y + 0.5) / m.height();
        row_a_[y] = static_cast<float>(std::cos(lat));
        row_b_[y] = static_cast<float>(-std::sin(lat));
      }
      return;
    }
    const PinholeModel& m = camera.pinhole();
    if (m.distortion().Any()) {
      // A distorted lens is not separable: one direction per pixel, undistorted once per lens
      // (a capture's images share one: the table is made for the first and reused).
      kind_ = kTable;
      width_ = m.width();
      table_ = LensTable(m);
      return;
    }
    kind_ = kPinhole;
    col_a_.resize(m.width());
    row_a_.resize(m.height());
    for (int x = 0; x < m.width(); ++x) col_a_[x] = static_cast<float>((x + 0.5 - m.cx()) / m.fx());
    for (int y = 0; y < m.height(); ++y)
      row_a_[y] = static_cast<float>((y + 0.5 - m.cy()) / m.fy());
  }

  Eigen::Vector3f operator()(int x, int y) const {
    if (kind_ == kEquirect) return {row_a_[y] * col_a_[x], row_b_[y], row_a_[y] * col_b_[x]};
    if (kind_ == kTable) return (*table_)[static_cast<size_t>(y) * width_ + x];
    return Eigen::Vector3f(col_a_[x], row_a_[y], 1.0f).normalized();
  }

 private:
  enum Kind { kEquirect, kPinhole, kTable } kind_ = kPinhole;
  int width_ = 0;
  std::vector<float> col_a_, col_b_, row_a_, row_b_;
  std::shared_ptr<const std::vector<Eigen::Vector3f>> table_;

  // The unit rays of every pixel centre of a distorted lens, from a cache of the last few
  // lenses (keyed by every parameter), shared between threads and casts.
  static std::shared_ptr<const std::vector<Eigen::Vector3f>> LensTable(const PinholeModel& m) {
    using Key = std::array<double, 11>;
    const Distortion& d = m.distortion();
    const Key key = {double(m.width()),
                     double(m.height()),
                     m.fx(),
                     m.fy(),
                     m.cx(),
                     m.cy(),
                     d.k1,
                     d.k2,
                     d.p1,
                     d.p2,
                     d.k3};
    static std::mutex mutex;
    static std::vector<std::pair<Key, std::shared_ptr<const std::vector<Eigen::Vector3f>>>> cache;
    {
      std::lock_guard<std::mutex> lock(mutex);
      for (const auto& [k, table] : cache) {
        if (k == key) return table;
      }
    }
    auto table =
        std::make_shared<std::vector<Eigen::Vector3f>>(static_cast<size_t>(m.width()) * m.height());
    tbb::parallel_for(0, m.height(), [&](int y) {
      for (int x = 0; x < m.width(); ++x) {
        (*table)[static_cast<size_t>(y) * m.width() + x] =
            m.PixelToRay(x + 0.5, y + 0.5).cast<float>();
      }
    });
    std::lock_guard<std::mutex> lock(mutex);
    if (cache.size() >= 4) cache.erase(cache.begin());  // the oldest lens goes
    cache.emplace_back(key, table);
    return table;
  }
};

// The camera rays of 4 × 4 tile (tx, ty) of a w × h image, in packet order (the most coherent
// packets of 16, docs/CONVENTIONS.md), with their pixels; returns how many lie in the image.
template <typename Directions>
int TileRays(int tx, int ty, int w, int h, const Eigen::Vector3f& origin,
             const Eigen::Matrix3f& world_from_camera, const Directions& dirs, Ray* rays, int* px,
             int* py) {
  int count = 0;
  for (int k = 0; k < kPacket; ++k) {
    const int x = 4 * tx + (k & 3), y = 4 * ty + (k >> 2);
    if (x >= w || y >= h) continue;
    px[count] = x;
    py[count] = y;
    rays[count].origin = origin;
    rays[count].direction = world_from_camera * dirs(x, y);
    ++count;
  }
  return count;
}

template <typename Model>
std::vector<Ray> PixelRays(const Pose& pose, const Model& model) {
  const int w = model.width(), h = model.height();
  std::vector<Ray> rays(static_cast<size_t>(w) * h);
  const PixelDirections dirs(model);
  const Eigen::Matrix3f r = pose.rotation.toRotationMatrix().cast<float>();
  const Eigen::Vector3f origin = pose.position.cast<float>();
  tbb::parallel_for(0, h, [&](int y) {
    for (int x = 0; x < w; ++x) {
      Ray& ray = rays[static_cast<size_t>(y) * w + x];
      ray.origin = origin;
      ray.direction = r * dirs(x, y);
    }
  });
  return rays;
}

}  // namespace

struct RaycastScene::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  size_t num_faces = 0;
  std::string last_error;

  ~Impl() {
    if (scene) rtcReleaseScene(scene);
    if (device) rtcReleaseDevice(device);
  }

  void Build(const std::vector<float>& vertices, const std::vector<uint32_t>& faces) {
    SG3D_CHECK(vertices.size() % 3 == 0 && faces.size() % 3 == 0);
    device = rtcNewDevice(nullptr);
    if (!device) Fail("cannot create the Embree device (error ", rtcGetDeviceError(nullptr), ")");
    rtcSetDeviceErrorFunction(device, OnEmbreeError, &last_error);
    scene = rtcNewScene(device);
    // Robust: the watertight triangle test, so that a ray through a shared vertex or edge hits
    // one of its faces. Meshes made from depth (and scanners) put vertices exactly on pixel
    // rays; with neither it nor the re-cast of misses, 10 % of such a panorama's rays slipped
    // through (docs/CONVENTIONS.md).
    rtcSetSceneFlags(scene, RTC_SCENE_FLAG_CONTEXT_FILTER_FUNCTION | RTC_SCENE_FLAG_ROBUST);
    rtcSetSceneBuildQuality(scene, RTC_BUILD_QUALITY_MEDIUM);
    num_faces = faces.size() / 3;
    if (num_faces > 0) {
      RTCGeometry geom = rtcNewGeometry(device, RTC_GEOMETRY_TYPE_TRIANGLE);
      // Buffers Embree allocates are padded as its SIMD loads require.
      auto* v = static_cast<float*>(rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0,
                                                            RTC_FORMAT_FLOAT3, 3 * sizeof(float),
                                                            vertices.size() / 3));
      auto* f = static_cast<uint32_t*>(rtcSetNewGeometryBuffer(
          geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), num_faces));
      if (!v || !f) Fail("Embree could not allocate the mesh buffers: ", last_error);
      std::memcpy(v, vertices.data(), vertices.size() * sizeof(float));
      std::memcpy(f, faces.data(), faces.size() * sizeof(uint32_t));
      rtcCommitGeometry(geom);
      rtcAttachGeometry(scene, geom);
      rtcReleaseGeometry(geom);
    }
    rtcCommitScene(scene);
    if (!last_error.empty()) Fail("cannot build the ray-casting scene: ", last_error);
  }
};

RaycastScene::RaycastScene(const Mesh& mesh) : impl_(std::make_unique<Impl>()) {
  impl_->Build(mesh.vertices, mesh.faces);
}

RaycastScene::RaycastScene(const std::vector<float>& vertices, const std::vector<uint32_t>& faces)
    : impl_(std::make_unique<Impl>()) {
  impl_->Build(vertices, faces);
}

RaycastScene::~RaycastScene() = default;

size_t RaycastScene::NumFaces() const { return impl_->num_faces; }

void RaycastScene::FirstHits(const Ray* rays, size_t n, RayHit* hits) const {
  const size_t packets = (n + kPacket - 1) / kPacket;
  RTCScene scene = impl_->scene;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, packets, 64), [&](const auto& range) {
    RTCIntersectContext context;
    alignas(64) RTCRayHit16 rh;
    alignas(64) int valid[kPacket];
    for (size_t p = range.begin(); p != range.end(); ++p) {
      const size_t begin = p * kPacket;
      const size_t count = std::min<size_t>(kPacket, n - begin);
      rtcInitIntersectContext(&context);
      FillPacket(rays, begin, count, &rh, valid);
      rtcIntersect16(valid, scene, &context, &rh);
      for (size_t k = 0; k < count; ++k) hits[begin + k] = HitOf(rh, static_cast<int>(k));
      RecastMisses(scene, rays + begin, static_cast<int>(count), hits + begin);
    }
  });
}

void RaycastScene::FirstHitsImage(const Pose& pose, const CameraModel& model, RayHit* hits) const {
  TiledFirstHits(pose, model.width(), model.height(), PixelDirections(model), hits);
}

template <typename Directions>
void RaycastScene::TiledFirstHits(const Pose& pose, int w, int h, const Directions& dirs,
                                  RayHit* hits) const {
  // 4 × 4 pixel tiles: the most coherent packets of 16 (docs/CONVENTIONS.md).
  const int tiles_x = (w + 3) / 4, tiles_y = (h + 3) / 4;
  const Eigen::Matrix3f r = pose.rotation.toRotationMatrix().cast<float>();
  const Eigen::Vector3f origin = pose.position.cast<float>();
  RTCScene scene = impl_->scene;
  tbb::parallel_for(tbb::blocked_range<int>(0, tiles_y), [&](const auto& range) {
    RTCIntersectContext context;
    alignas(64) RTCRayHit16 rh;
    alignas(64) int valid[kPacket];
    Ray rays[kPacket];
    int px[kPacket], py[kPacket];
    for (int ty = range.begin(); ty != range.end(); ++ty) {
      for (int tx = 0; tx < tiles_x; ++tx) {
        const int count = TileRays(tx, ty, w, h, origin, r, dirs, rays, px, py);
        rtcInitIntersectContext(&context);
        context.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;  // camera rays of one 4×4 tile
        FillPacket(rays, 0, count, &rh, valid);
        rtcIntersect16(valid, scene, &context, &rh);
        RayHit lane_hits[kPacket];
        for (int k = 0; k < count; ++k) lane_hits[k] = HitOf(rh, k);
        RecastMisses(scene, rays, count, lane_hits);
        for (int k = 0; k < count; ++k) hits[static_cast<size_t>(py[k]) * w + px[k]] = lane_hits[k];
      }
    }
  });
}

std::vector<RayHit> RaycastScene::FirstHits(const std::vector<Ray>& rays) const {
  std::vector<RayHit> hits(rays.size());
  FirstHits(rays.data(), rays.size(), hits.data());
  return hits;
}

void RaycastScene::AllHits(const Ray* rays, size_t n, std::vector<uint32_t>* offsets,
                           std::vector<RayHit>* hits) const {
  CollectAllHits(rays, n, false, offsets, hits);
}

void RaycastScene::AllHitsImage(const Pose& pose, const CameraModel& model,
                                std::vector<uint32_t>* offsets, std::vector<RayHit>* hits) const {
  TiledAllHits(pose, model.width(), model.height(), PixelDirections(model), offsets, hits);
}

template <typename Directions>
void RaycastScene::TiledAllHits(const Pose& pose, int w, int h, const Directions& dirs,
                                std::vector<uint32_t>* offsets, std::vector<RayHit>* hits) const {
  // Rays are made inside 4 × 4 tiles and traced as coherent packets, as in TiledFirstHits; each
  // band of four rows keeps its hits in one vector with each pixel's span, and the bands are
  // stitched in pixel order at the end. (Making every ray first, then reordering them into tiles,
  // cost 200 MB of page faults per 2048 × 1024 panorama and most of the time.)
  const int tiles_x = (w + 3) / 4, tiles_y = (h + 3) / 4;
  const Eigen::Matrix3f r = pose.rotation.toRotationMatrix().cast<float>();
  const Eigen::Vector3f origin = pose.position.cast<float>();
  RTCScene scene = impl_->scene;
  struct Band {
    std::vector<RayHit> hits;
    std::vector<std::pair<uint32_t, uint32_t>> span;  // per pixel of the band: (start, count)
  };
  // Kept per calling thread between casts: a 2048 × 1024 panorama's bands hold 16 MB of spans,
  // and fresh ones cost their page faults on every cast (a sixth of a query over many cameras).
  // (The lambdas below run on TBB's threads: they must see the caller's vector, by reference,
  // not name the thread_local, which is each thread's own.)
  thread_local std::vector<Band> kept;
  std::vector<Band>& bands = kept;
  bands.resize(tiles_y);
  for (Band& b : bands) b.hits.clear();
  tbb::parallel_for(tbb::blocked_range<int>(0, tiles_y), [&](const auto& range) {
    std::vector<RayHit> lanes[kPacket];
    Ray rays[kPacket];
    int px[kPacket], py[kPacket];
    for (int ty = range.begin(); ty != range.end(); ++ty) {
      Band& band = bands[ty];
      band.span.assign(static_cast<size_t>(4) * w, {0, 0});
      for (int tx = 0; tx < tiles_x; ++tx) {
        const int count = TileRays(tx, ty, w, h, origin, r, dirs, rays, px, py);
        CollectPacket(scene, rays, count, true, lanes);
        for (int k = 0; k < count; ++k) {
          band.span[static_cast<size_t>(py[k] - 4 * ty) * w + px[k]] = {
              static_cast<uint32_t>(band.hits.size()), static_cast<uint32_t>(lanes[k].size())};
          band.hits.insert(band.hits.end(), lanes[k].begin(), lanes[k].end());
        }
      }
    }
  });
  const size_t n = static_cast<size_t>(w) * h;
  ReserveHuge(offsets, n + 1);
  offsets->assign(n + 1, 0);
  size_t i = 0;  // pixels in order: each band's spans, row by row
  for (const Band& band : bands) {
    for (size_t j = 0; j < band.span.size() && i < n; ++j, ++i) {
      (*offsets)[i + 1] = (*offsets)[i] + band.span[j].second;
    }
  }
  ReserveHuge(hits, offsets->back());
  hits->resize(offsets->back());
  tbb::parallel_for(0, tiles_y, [&](int ty) {
    const Band& band = bands[ty];
    for (int y = 4 * ty; y < std::min(h, 4 * ty + 4); ++y) {
      for (int x = 0; x < w; ++x) {
        const size_t i = static_cast<size_t>(y) * w + x;
        const auto [start, count] = band.span[static_cast<size_t>(y - 4 * ty) * w + x];
        std::copy(band.hits.begin() + start, band.hits.begin() + start + count,
                  hits->begin() + (*offsets)[i]);
      }
    }
  });
}

void RaycastScene::CollectAllHits(const Ray* rays, size_t n, bool coherent,
                                  std::vector<uint32_t>* offsets, std::vector<RayHit>* hits) const {
  // Rays go in chunks; each chunk collects its hits in one vector, reusing the per-lane lists of
  // a packet, so that no allocation happens per ray. Chunks are stitched in order at the end.
  constexpr size_t kChunk = 64 * kPacket;
  const size_t chunks = (n + kChunk - 1) / kChunk;
  std::vector<std::vector<RayHit>> chunk_hits(chunks);
  std::vector<uint32_t> counts(n, 0);
  RTCScene scene = impl_->scene;
  tbb::parallel_for(size_t{0}, chunks, [&](size_t c) {
    std::vector<RayHit> lanes[kPacket];
    const size_t chunk_end = std::min(n, (c + 1) * kChunk);
    for (size_t begin = c * kChunk; begin < chunk_end; begin += kPacket) {
      const size_t count = std::min<size_t>(kPacket, chunk_end - begin);
      CollectPacket(scene, rays + begin, static_cast<int>(count), coherent, lanes);
      for (size_t k = 0; k < count; ++k) {
        counts[begin + k] = static_cast<uint32_t>(lanes[k].size());
        chunk_hits[c].insert(chunk_hits[c].end(), lanes[k].begin(), lanes[k].end());
      }
    }
  });
  offsets->assign(n + 1, 0);
  for (size_t i = 0; i < n; ++i) (*offsets)[i + 1] = (*offsets)[i] + counts[i];
  hits->clear();
  hits->reserve(offsets->back());
  for (const auto& ch : chunk_hits) hits->insert(hits->end(), ch.begin(), ch.end());
}

std::vector<Ray> RaycastScene::PanoramaRays(const Pose& pose, const EquirectangularModel& model) {
  return PixelRays(pose, CameraModel(model));
}

std::vector<Ray> RaycastScene::PinholeRays(const Pose& pose, const PinholeModel& model) {
  return PixelRays(pose, CameraModel(model));
}

std::vector<uint32_t> RaycastScene::LabelImage(const Pose& world_from_camera,
                                               const CameraModel& model,
                                               const std::vector<int>& face_label) const {
  std::vector<RayHit> hits(static_cast<size_t>(model.width()) * model.height());
  FirstHitsImage(world_from_camera, model, hits.data());
  std::vector<uint32_t> labels(hits.size(), 0);
  for (size_t i = 0; i < hits.size(); ++i) {
    const uint32_t f = hits[i].face;
    if (f != kInvalidFace && f < face_label.size() && face_label[f] >= 0) {
      labels[i] = static_cast<uint32_t>(face_label[f] + 1);
    }
  }
  return labels;
}

}  // namespace sg3d
