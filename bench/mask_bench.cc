// Drawn masks cast onto the mesh (edits/reshape.h, docs/SERVE.md), measured on a built building
// against its truth: for each true object the truth lets a panorama see (at least 200 pixels of
// its verification view), the person's drawing is the true object's pixels in that view (grown
// or shrunk by --margin pixels, a hand's imprecision); it is given to the built object holding
// most of the true object's faces (a corrected mask) or, where none holds any, added as a new
// object. Reports, per object and as medians: the IoU of the object's mask in that view before
// and after against the drawing, and the time of the whole edit (mesh read, Embree scene,
// cast, recast instances, attributes and relations stages). Each edit is rolled back.
//
//   build/bin/mask_bench B.db GT.db [--margin PX] [--objects N]
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

#include "db/database.h"
#include "db/mesh_store.h"
#include "db/readers.h"
#include "framing/frame_set.h"
#include "pipeline/review.h"
#include "query/scene_query.h"
#include "raycast/raycast_scene.h"
#include "util/error.h"
#include "util/rle.h"

namespace sg3d {
namespace {

std::map<int64_t, std::vector<uint32_t>> Faces(db::Database& db) {
  std::map<int64_t, std::vector<uint32_t>> out;
  db::Statement s = db.Prepare(
      "SELECT object_id, face_id FROM face_segment "
      "WHERE object_id IS NOT NULL ORDER BY 1, 2");
  while (s.Step()) out[s.Int(0)].push_back(static_cast<uint32_t>(s.Int(1)));
  return out;
}

double IoU(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  size_t both = 0, either = 0;
  for (size_t p = 0; p < a.size(); ++p) both += a[p] && b[p], either += a[p] || b[p];
  return either ? static_cast<double>(both) / either : 1.0;
}

// Grows (margin > 0) or shrinks (< 0) a mask by |margin| pixels (a square neighbourhood).
std::vector<uint8_t> Margin(const std::vector<uint8_t>& m, int w, int h, int margin) {
  if (margin == 0) return m;
  std::vector<uint8_t> out(m.size());
  const int r = std::abs(margin);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      bool any = false, all = true;
      for (int dy = -r; dy <= r; ++dy) {
        for (int dx = -r; dx <= r; ++dx) {
          const int xx = x + dx, yy = y + dy;
          const bool v = xx >= 0 && yy >= 0 && xx < w && yy < h && m[yy * w + xx];
          any = any || v, all = all && v;
        }
      }
      out[y * w + x] = margin > 0 ? any : all;
    }
  }
  return out;
}

double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

int Run(int argc, char** argv) {
  if (argc < 3) Fail("usage: mask_bench B.db GT.db [--margin PX] [--objects N]");
  int margin = 0;
  size_t limit = 1000;
  for (int i = 3; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    if (flag == "--margin")
      margin = std::atoi(argv[i + 1]);
    else if (flag == "--objects")
      limit = std::strtoul(argv[i + 1], nullptr, 10);
    else
      Fail("unknown option ", flag);
  }
  auto db = db::Database::Open(argv[1], db::Database::Mode::kExisting);
  auto gt = db::Database::Open(argv[2], db::Database::Mode::kReadOnly);
  const Mesh mesh = db::ReadMesh(*db);
  const RaycastScene scene(mesh);
  const auto truth = Faces(*gt);
  std::vector<int64_t> owner(mesh.NumFaces(), 0);
  for (const auto& [o, faces] : Faces(*db)) {
    for (uint32_t f : faces) owner[f] = o;
  }
  std::map<int64_t, std::string> cls;
  {
    db::Statement s = gt->Prepare("SELECT id, class FROM object");
    while (s.Step()) cls[s.Int(0)] = s.Text(1);
  }
  const std::vector<db::PanoramaRow> cams = db::ReadCameraImages(*db);
  std::printf("%zu faces, %zu true objects, %zu cameras, margin %d px\n", mesh.NumFaces(),
              truth.size(), cams.size(), margin);
  std::printf("%8s %-14s %-8s %8s %8s %8s %8s\n", "truth", "class", "edit", "pixels", "before",
              "after", "ms");
  std::vector<double> before_fix, after_fix, after_add, ms;
  size_t done = 0;
  for (const auto& [t, faces] : truth) {
    if (done >= limit) break;
    std::vector<int> label(mesh.NumFaces(), -1);
    for (uint32_t f : faces) label[f] = 0;
    int64_t camera = 0;
    size_t most = 0;
    for (const db::PanoramaRow& c : cams) {
      const std::vector<uint32_t> l = scene.LabelImage(c.world_from_camera, c.Model(), label);
      const size_t n = static_cast<size_t>(std::count(l.begin(), l.end(), 1u));
      if (n > most) most = n, camera = c.id;
    }
    if (!camera) continue;
    const query::CameraSpec pano = query::StoredCamera(*db, camera);
    const FrameSpec f = CropFrame(pano.world_from_camera, mesh.FaceSetExtent(faces).box, 480);
    const query::CameraSpec view =
        query::FrameCamera(pano.world_from_camera, f.PanoFromFrame(), f.Model());
    const std::vector<uint32_t> l = scene.LabelImage(view.world_from_camera, view.Pinhole(), label);
    std::vector<uint8_t> drawn(l.size());
    for (size_t p = 0; p < l.size(); ++p) drawn[p] = l[p] == 1;
    drawn = Margin(drawn, f.Width(), f.Height(), margin);
    const size_t pixels = static_cast<size_t>(std::count(drawn.begin(), drawn.end(), 1));
    if (pixels < 200) continue;
    std::map<int64_t, size_t> shared;
    for (uint32_t fc : faces) {
      if (owner[fc]) ++shared[owner[fc]];
    }
    int64_t object = 0;
    for (const auto& [o, n] : shared) {
      if (!object || n > shared[object]) object = o;
    }
    double before = 0;
    if (object) {
      query::SceneQuery q(*db);
      before = IoU(DecodeMask(q.Mask(view, object, query::MaskKind::kVisible)), drawn);
    }
    db::Transaction txn(*db);  // rolled back: each edit on the building as built
    edits::Reshape r;
    r.object = object;
    r.cls = object ? "" : cls[t];
    r.changed_by = "mask_bench";
    const auto start = std::chrono::steady_clock::now();
    int64_t id = 0;
    try {
      id = DrawMask(*db, r, view.world_from_camera, view.Pinhole(), drawn, [](const std::string&) {
           }).second;
    } catch (const Error& e) {
      std::printf("%8lld %-14s refused: %s\n", static_cast<long long>(t), cls[t].c_str(), e.what());
      continue;
    }
    const double elapsed =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    query::SceneQuery q(*db);
    const double after = IoU(DecodeMask(q.Mask(view, id, query::MaskKind::kVisible)), drawn);
    std::printf("%8lld %-14s %-8s %8zu %8.3f %8.3f %8.0f\n", static_cast<long long>(t),
                cls[t].c_str(), object ? "mask" : "add", pixels, before, after, elapsed);
    (object ? after_fix : after_add).push_back(after);
    if (object) before_fix.push_back(before);
    ms.push_back(elapsed);
    ++done;
  }
  std::printf(
      "medians: corrected %zu, IoU before %.3f after %.3f (min %.3f); added %zu, IoU "
      "%.3f (min %.3f); %.0f ms an edit\n",
      after_fix.size(), Median(before_fix), Median(after_fix),
      after_fix.empty() ? 0 : *std::min_element(after_fix.begin(), after_fix.end()),
      after_add.size(), Median(after_add),
      after_add.empty() ? 0 : *std::min_element(after_add.begin(), after_add.end()), Median(ms));
  return 0;
}

}  // namespace
}  // namespace sg3d

int main(int argc, char** argv) {
  try {
    return sg3d::Run(argc, argv);
  } catch (const std::exception& e) {
    std::fprintf(stderr, "mask_bench: %s\n", e.what());
    return 1;
  }
}
