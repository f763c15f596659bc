#include "synth/synth.h"

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <set>

#include "datasets/ingest.h"
#include "db/database.h"
#include "db/readers.h"
#include "db/stage_scope.h"
#include "geometry/depth_mesh.h"
#include "raycast/raycast_scene.h"
#include "scan/mesh_io.h"
#include "scan/scan.h"
#include "sql/synth_sql.h"
#include "synth/building.h"
#include "synth/render.h"
#include "util/error.h"
#include "util/json_fields.h"
#include "util/progress.h"
#include "util/rle.h"

namespace sg3d {

namespace fs = std::filesystem;
using Eigen::Vector3d;

void SynthOptions::Check() const {
  auto in = [](double v, double lo, double hi) { return v >= lo && v <= hi; };
  if (!in(floors, 1, 10)) Fail("synth: --floors must be 1..10, got ", floors);
  if (!in(rooms, 1, 40)) Fail("synth: --rooms must be 1..40, got ", rooms);
  if (pano_width < 64 || pano_width > 8192 || pano_width % 2 != 0) {
    Fail("synth: --pano-width must be even and in 64..8192, got ", pano_width);
  }
  if (!in(max_cameras_per_room, 1, 10)) Fail("synth: max_cameras_per_room must be 1..10");
  if (!in(max_edge, 0.02, 1.0)) Fail("synth: max_edge must be in [0.02, 1] m, got ", max_edge);
  if (!in(pose_noise_m, 0, 1)) Fail("synth: pose noise must be in [0, 1] m");
  if (!in(pose_noise_deg, 0, 20)) Fail("synth: rotation noise must be in [0, 20] degrees");
  if (!in(vertex_noise_m, 0, 0.1)) Fail("synth: vertex noise must be in [0, 0.1] m");
  if (!in(fragmentation, 0, 1)) Fail("synth: fragmentation must be in [0, 1]");
  if (!in(hole_fraction, 0, 0.5)) Fail("synth: hole fraction must be in [0, 0.5]");
  if (!in(jpeg_quality, 1, 100)) Fail("synth: jpeg quality must be 1..100");
  if (mesh != "model" && mesh != "depth") {
    Fail("synth: --mesh must be model or depth, got '", mesh, "'");
  }
  if (scan_width < 64 || scan_width > 4096 || scan_width % 2 != 0) {
    Fail("synth: --scan-width must be even and in 64..4096, got ", scan_width);
  }
  if (!in(walk_frames, 0, 20000)) Fail("synth: --walk must be 0..20000 frames, got ", walk_frames);
  if (!in(walk_width, 16, 4096) || !in(walk_height, 16, 4096)) {
    Fail("synth: --walk-size must be 16..4096 a side, got ", walk_width, "x", walk_height);
  }
  if (!in(walk_fov, 20, 120)) Fail("synth: --walk-fov must be 20..120 degrees, got ", walk_fov);
  if (!panoramas && walk_frames == 0) Fail("synth: --no-panoramas needs --walk N");
  if (!in(walk_k1, -0.5, 0.5) || !in(walk_k2, -0.5, 0.5)) {
    Fail("synth: --walk-k1 and --walk-k2 must be in [-0.5, 0.5]");
  }
}

std::string SynthOptions::ToJson() const {
  return nlohmann::json{{"seed", seed},
                        {"floors", floors},
                        {"rooms", rooms},
                        {"pano_width", pano_width},
                        {"max_cameras_per_room", max_cameras_per_room},
                        {"max_edge", max_edge},
                        {"pose_noise_m", pose_noise_m},
                        {"pose_noise_deg", pose_noise_deg},
                        {"vertex_noise_m", vertex_noise_m},
                        {"fragmentation", fragmentation},
                        {"hole_fraction", hole_fraction},
                        {"mesh", mesh},
                        {"scan_width", scan_width},
                        {"mirror", mirror},
                        {"picture", picture},
                        {"jpeg_quality", jpeg_quality},
                        {"walk_frames", walk_frames},
                        {"walk_width", walk_width},
                        {"walk_height", walk_height},
                        {"walk_fov", walk_fov},
                        {"walk_k1", walk_k1},
                        {"walk_k2", walk_k2},
                        {"panoramas", panoramas}}
      .dump();
}

SynthOptions SynthOptions::FromJson(const std::string& text) {
  const json_fields::OptionsJson j("synth options", text);
  SynthOptions o;
  j.Get("seed", &o.seed);
  j.Get("floors", &o.floors);
  j.Get("rooms", &o.rooms);
  j.Get("pano_width", &o.pano_width);
  j.Get("max_cameras_per_room", &o.max_cameras_per_room);
  j.Get("max_edge", &o.max_edge);
  j.Get("pose_noise_m", &o.pose_noise_m);
  j.Get("pose_noise_deg", &o.pose_noise_deg);
  j.Get("vertex_noise_m", &o.vertex_noise_m);
  j.Get("fragmentation", &o.fragmentation);
  j.Get("hole_fraction", &o.hole_fraction);
  j.Get("mesh", &o.mesh);
  j.Get("scan_width", &o.scan_width);
  j.Get("mirror", &o.mirror);
  j.Get("picture", &o.picture);
  j.Get("jpeg_quality", &o.jpeg_quality);
  j.Get("walk_frames", &o.walk_frames);
  j.Get("walk_width", &o.walk_width);
  j.Get("walk_height", &o.walk_height);
  j.Get("walk_fov", &o.walk_fov);
  j.Get("walk_k1", &o.walk_k1);
  j.Get("walk_k2", &o.walk_k2);
  j.Get("panoramas", &o.panoramas);
  return o;
}

namespace {

// Independent random streams, so that changing one knob does not move everything else.
enum Stream : uint64_t { kLayout = 1, kHoles = 2, kVertexNoise = 3, kPoseNoise = 4 };
Random StreamRandom(uint64_t seed, Stream s) { return Random(seed * 1000003u + s); }

// Removes clusters of faces (holes a scanner leaves): around random seed faces, the faces of
// the same orientation within 0.12 m. Returns, for each kept face, its index in the input.
std::vector<uint32_t> PunchHoles(const Mesh& mesh, double fraction, Random* r) {
  const size_t nf = mesh.NumFaces();
  std::vector<bool> removed(nf, false);
  const size_t target = static_cast<size_t>(std::llround(fraction * nf));
  std::vector<Vector3d> centroid(nf), normal(nf);
  for (size_t f = 0; f < nf; ++f) {
    centroid[f] = mesh.FaceCentroid(f);
    normal[f] = mesh.FaceCross(f).normalized();
  }
  size_t count = 0;
  for (int guard = 0; count < target && guard < 100000; ++guard) {
    const size_t seed_face = static_cast<size_t>(r->Uniform() * nf);
    const double radius = r->Uniform(0.05, 0.15);
    for (size_t f = 0; f < nf && count < target; ++f) {
      if (!removed[f] && (centroid[f] - centroid[seed_face]).norm() < radius &&
          normal[f].dot(normal[seed_face]) > 0.9) {
        removed[f] = true;
        ++count;
      }
    }
  }
  std::vector<uint32_t> kept;
  kept.reserve(nf - count);
  for (size_t f = 0; f < nf; ++f) {
    if (!removed[f]) kept.push_back(static_cast<uint32_t>(f));
  }
  return kept;
}

// The scanner-like mesh (SynthOptions::mesh "depth"): per panorama, the exact mesh's depth
// from the true pose at scan_width, range noise along each ray, clusters of pixels dropped
// (dark, shiny or out-of-range spots), a depth-made mesh; the panoramas' meshes together.
// `source` receives, per face, the exact face its vertices' rays hit most (its tag).
Mesh DepthScan(const Mesh& exact, const RaycastScene& scene, const std::vector<Pose>& poses,
               const SynthOptions& o, Random* r, std::vector<uint32_t>* source) {
  const EquirectangularModel model(o.scan_width, o.scan_width / 2);
  const size_t n = static_cast<size_t>(model.width()) * model.height();
  Mesh scanned;
  source->clear();
  std::vector<RayHit> hits(n);
  std::vector<float> depth(n);
  std::vector<uint32_t> vertex_pixel;
  for (const Pose& pose : poses) {
    scene.FirstHitsImage(pose, model, hits.data());
    for (size_t i = 0; i < n; ++i) {
      depth[i] = hits[i].face == kInvalidFace
                     ? 0.0f
                     : static_cast<float>(hits[i].t + r->Normal(o.vertex_noise_m));
    }
    // Holes: discs of 2–8 pixels' radius until hole_fraction of the pixels are gone.
    const size_t target = static_cast<size_t>(o.hole_fraction * n);
    for (size_t gone = 0, guard = 0; gone < target && guard < 100000; ++guard) {
      const int cx = static_cast<int>(r->Uniform() * model.width());
      const int cy = static_cast<int>(r->Uniform() * model.height());
      const int radius = static_cast<int>(r->Uniform(2, 8));
      for (int y = std::max(0, cy - radius); y <= std::min(model.height() - 1, cy + radius); ++y) {
        for (int dx = -radius; dx <= radius; ++dx) {
          if (dx * dx + (y - cy) * (y - cy) > radius * radius) continue;
          const size_t i = static_cast<size_t>(y) * model.width() +
                           (cx + dx + model.width()) % model.width();
          if (depth[i] > 0) {
            depth[i] = 0;
            ++gone;
          }
        }
      }
    }
    const Mesh part = MeshFromDepthPanorama(depth, model, pose, {}, &vertex_pixel);
    for (size_t f = 0; f < part.NumFaces(); ++f) {
      // The exact face most of its three vertices' rays hit (the first one's on a tie).
      uint32_t hit[3];
      int k_used = 0;
      for (int k = 0; k < 3; ++k) {
        const uint32_t px = vertex_pixel[part.faces[3 * f + k]];
        if (px != kNoPixel) hit[k_used++] = hits[px].face;
      }
      uint32_t tag_face = hit[0];
      if (k_used == 3 && hit[1] == hit[2]) tag_face = hit[1];
      source->push_back(tag_face);
    }
    scanned.Append(part);
  }
  SG3D_CHECK(source->size() == scanned.NumFaces(), "a depth face without its source");
  (void)exact;
  return scanned;
}

// The walk's lens: walk_fov horizontally (undistorted), square pixels, a centred principal
// point, radial distortion walk_k1, walk_k2.
PinholeModel WalkLens(const SynthOptions& o) {
  const double f = 0.5 * o.walk_width / std::tan(0.5 * o.walk_fov * M_PI / 180);
  Distortion d;
  d.k1 = o.walk_k1;
  d.k2 = o.walk_k2;
  return PinholeModel(o.walk_width, o.walk_height, f, f, 0.5 * o.walk_width, 0.5 * o.walk_height,
                      d);
}

// Frame k of n of the walk, at standing spot `spot_pose` (one of `spots`): the frames of a
// spot turn once around it, stepping along a 0.3 m circle about the spot and looking outward,
// tilted down by 10° to 30° (two turns' worth of tilts alternate), so that neighbouring
// frames overlap as a hand-held capture's do.
Pose WalkPose(const Pose& spot_pose, int k, int n, size_t spots) {
  const double per_spot = static_cast<double>(n) / static_cast<double>(spots);
  const double at = std::fmod(k, per_spot) / per_spot;  // 0..1 around this spot
  const double yaw = 2 * M_PI * at;
  const double pitch = -(10 + 20 * (0.5 + 0.5 * std::sin(6 * M_PI * at))) * M_PI / 180;
  const Vector3d centre = spot_pose.position;
  const Vector3d step(0.3 * std::cos(yaw), 0.3 * std::sin(yaw), 0);
  const Vector3d forward(std::cos(pitch) * std::cos(yaw), std::cos(pitch) * std::sin(yaw),
                         std::sin(pitch));
  const Vector3d down(0, 0, -1);
  const Vector3d right = down.cross(forward).normalized();  // camera x
  Eigen::Matrix3d r;
  r.col(0) = right;
  r.col(1) = forward.cross(right);  // camera y, pointing down-ish
  r.col(2) = forward;
  Pose p;
  p.rotation = Eigen::Quaterniond(r).normalized();
  p.position = centre + step;
  return p;
}

Pose PerturbPose(const Pose& p, double sigma_m, double sigma_deg, Random* r) {
  Pose out = p;
  out.position += Vector3d(r->Normal(sigma_m), r->Normal(sigma_m), r->Normal(sigma_m));
  const Vector3d axis_angle = Vector3d(r->Normal(1), r->Normal(1), r->Normal(1)) *
                              (sigma_deg * M_PI / 180.0 / std::sqrt(3.0));
  if (axis_angle.norm() > 0) {
    out.rotation =
        (Eigen::Quaterniond(Eigen::AngleAxisd(axis_angle.norm(), axis_angle.normalized())) *
         p.rotation)
            .normalized();
  }
  return out;
}

void WriteDistractors(const synth::Building& b, const std::vector<uint32_t>& kept_faces,
                      const std::string& path) {
  nlohmann::ordered_json j;
  j["format"] = "sg3d-distractors";
  j["version"] = 1;
  j["distractors"] = nlohmann::ordered_json::array();
  const auto& tags = b.builder.tags();
  for (size_t k = 0; k < b.distractors.size(); ++k) {
    const auto& d = b.distractors[k];
    const synth::SurfaceKind kind =
        d.kind == "mirror" ? synth::SurfaceKind::kMirror : synth::SurfaceKind::kPicture;
    nlohmann::ordered_json e;
    e["kind"] = d.kind;
    e["looks_like"] =
        d.looks_like.empty() ? nlohmann::ordered_json() : nlohmann::ordered_json(d.looks_like);
    e["room"] = "room_" + std::to_string(d.room);
    e["corners"] = nlohmann::ordered_json::array();
    for (const auto& c : d.corners) e["corners"].push_back({c.x(), c.y(), c.z()});
    e["faces"] = nlohmann::ordered_json::array();
    for (size_t f = 0; f < kept_faces.size(); ++f) {
      const auto& t = tags[kept_faces[f]];
      if (t.kind == kind && t.room == static_cast<uint32_t>(d.room + 1)) e["faces"].push_back(f);
    }
    j["distractors"].push_back(e);
  }
  std::ofstream out(path);
  if (!out) Fail(path, ": cannot open for writing");
  out << j.dump(2) << "\n";
}

// The floor plan as built (`plan.json` beside scan.json): room rectangles, their doors and the
// heights, which the ZInD layout (sg3d synth --layout zind) draws its room layouts from.
void WritePlan(const synth::Building& b, const synth::BuildingOptions& o, const std::string& path) {
  nlohmann::ordered_json j;
  j["format"] = "sg3d-synth-plan";
  j["version"] = 1;
  j["wall"] = synth::kWallThickness;
  j["door_height"] = synth::kDoorHeight;
  j["ceiling_height"] = o.ceiling_height;
  j["rooms"] = nlohmann::ordered_json::array();
  for (size_t i = 0; i < b.rooms.size(); ++i) {
    const synth::RoomPlan& r = b.rooms[i];
    nlohmann::ordered_json room = {{"name", "room_" + std::to_string(i)},
                                   {"floor", r.floor},
                                   {"z0", r.z0},
                                   {"rect", {r.rect.x0, r.rect.y0, r.rect.x1, r.rect.y1}},
                                   {"category", r.category}};
    room["doors"] = nlohmann::ordered_json::array();
    for (const synth::Door& d : r.doors) {
      room["doors"].push_back({{"edge", d.edge}, {"a", d.a}, {"b", d.b}});
    }
    j["rooms"].push_back(room);
  }
  std::ofstream out(path);
  if (!out) Fail(path, ": cannot open for writing");
  out << j.dump(2) << "\n";
}

// The truth's floors and rooms (each room's box inside its walls), and the building's floor
// count and area. Returns the room ids, by the building's room index.
std::vector<int64_t> WriteTruthFloorsAndRooms(db::Database& db, int64_t building_id,
                                              const synth::Building& b,
                                              const synth::BuildingOptions& bo, int floors) {
  std::vector<int64_t> floor_ids;
  for (int f = 0; f < floors; ++f) {
    db.Prepare(sql::kInsertFloor)
        .Run(building_id, f, f * bo.storey_height, f * bo.storey_height + bo.ceiling_height);
    floor_ids.push_back(db.LastInsertRowId());
  }
  double total_area = 0;
  std::vector<int64_t> room_ids;
  db::Statement insert_room = db.Prepare(sql::kInsertRoom);
  for (size_t i = 0; i < b.rooms.size(); ++i) {
    const auto& room = b.rooms[i];
    const synth::Rect in = room.rect.Grow(-0.05);
    const double h = bo.ceiling_height;
    total_area += in.Area();
    insert_room.Run(building_id, floor_ids[room.floor], "room_" + std::to_string(i), room.category,
                    in.Area(), 0.5 * (in.x0 + in.x1), 0.5 * (in.y0 + in.y1), room.z0 + h / 2,
                    in.Width(), in.Depth(), h, in.Area() * h);
    room_ids.push_back(db.LastInsertRowId());
  }
  db.Prepare(sql::kUpdateBuildingGt).Run(building_id, floors, total_area);
  return room_ids;
}

}  // namespace

SynthResult Synthesize(const std::string& out_dir, const SynthOptions& o) {
  o.Check();
  fs::create_directories(fs::path(out_dir) / (o.panoramas ? "pano" : ""));

  // 1. The building, exact.
  synth::BuildingOptions bo;
  bo.floors = o.floors;
  bo.rooms_per_floor = o.rooms;
  bo.max_edge = o.max_edge;
  bo.fragmentation = o.fragmentation;
  bo.mirror = o.mirror;
  bo.picture = o.picture;
  bo.max_cameras_per_room = o.max_cameras_per_room;
  Random layout = StreamRandom(o.seed, kLayout);
  synth::Building b(&layout, bo);
  synth::GenerateBuilding(bo, &layout, &b);
  const Mesh& exact = b.builder.mesh();
  const auto& tags = b.builder.tags();
  const RaycastScene scene(exact);

  // 2. Panoramas from the true poses: images and true instance maps.
  Scan scan;
  scan.dir = out_dir;
  scan.json_path = (fs::path(out_dir) / "scan.json").string();
  scan.name = "synthetic building (seed " + std::to_string(o.seed) + ")";
  scan.mesh_file = "mesh.ply";
  scan.mesh_path = (fs::path(out_dir) / scan.mesh_file).string();
  std::vector<std::map<uint32_t, Rle>> instances;
  std::vector<int> camera_room;  // per scan camera (panoramas, then images): its room
  // Renders `cam` from its true pose through `model`, writes its image and keeps its truth.
  auto render = [&](const ScanCamera& cam, const CameraModel& model, int room) {
    const synth::ImageRender r = synth::RenderImage(b, scene, cam.world_from_camera, model);
    const cv::Mat image(r.height, r.width, CV_8UC3, const_cast<uint8_t*>(r.bgr.data()));
    if (!cv::imwrite(cam.path, image, {cv::IMWRITE_JPEG_QUALITY, o.jpeg_quality})) {
      Fail(cam.path, ": cannot write the image");
    }
    if (!r.depth.empty()) {  // millimetres, as ScanNet's and phone captures' depth PNGs
      cv::Mat mm(r.height, r.width, CV_16UC1);
      for (size_t i = 0; i < r.depth.size(); ++i) {
        const float d = std::round(r.depth[i] * 1000.0f);
        mm.at<uint16_t>(static_cast<int>(i / r.width), static_cast<int>(i % r.width)) =
            d > 0 && d <= 65535.0f ? static_cast<uint16_t>(d) : 0;
      }
      if (!cv::imwrite(DepthPathOf(cam.path), mm)) {
        Fail(DepthPathOf(cam.path), ": cannot write the depth image");
      }
    }
    instances.push_back(EncodeLabels(r.instances.data(), r.height, r.width));
    camera_room.push_back(room);
  };
  for (size_t c = 0; c < b.cameras.size() && o.panoramas; ++c) {
    char name[32];
    std::snprintf(name, sizeof name, "pano_%03zu", c);
    ScanCamera cam;
    cam.name = name;
    cam.file = std::string("pano/") + name + ".jpg";
    cam.path = (fs::path(out_dir) / cam.file).string();
    cam.width = o.pano_width;
    cam.height = o.pano_width / 2;
    cam.world_from_camera = b.cameras[c].pose;
    render(cam, EquirectangularModel(cam.width, cam.height), b.cameras[c].room);
    scan.panoramas.push_back(cam);
  }
  // The walk: frames shared evenly among the standing spots, in order.
  if (o.walk_frames > 0) {
    fs::create_directories(fs::path(out_dir) / "frames");
    const PinholeModel lens = WalkLens(o);
    Progress progress("synth", "frames", static_cast<size_t>(o.walk_frames));
    for (int k = 0; k < o.walk_frames; ++k) {
      const size_t spot = static_cast<size_t>(k) * b.cameras.size() / o.walk_frames;
      char name[32];
      std::snprintf(name, sizeof name, "frame_%05d", k);
      ScanCamera cam;
      cam.name = name;
      cam.file = std::string("frames/") + name + ".jpg";
      cam.path = (fs::path(out_dir) / cam.file).string();
      cam.width = o.walk_width;
      cam.height = o.walk_height;
      cam.intrinsics =
          PinholeIntrinsics{lens.fx(), lens.fy(), lens.cx(), lens.cy(), lens.distortion()};
      cam.world_from_camera = WalkPose(b.cameras[spot].pose, k, o.walk_frames, b.cameras.size());
      render(cam, lens, b.cameras[spot].room);
      scan.images.push_back(cam);
      progress.Add();
    }
  }

  // 3. The scanned mesh: holes, then vertex noise; or made from depth. Face ids of gt.db index
  // this mesh; kept[f] is the exact face whose tag face f has.
  Random holes = StreamRandom(o.seed, kHoles);
  std::vector<uint32_t> kept;
  Mesh scanned;
  if (o.mesh == "depth") {
    std::vector<Pose> true_poses;
    for (const ScanCamera& cam : scan.panoramas) true_poses.push_back(cam.world_from_camera);
    scanned = DepthScan(exact, scene, true_poses, o, &holes, &kept);
  } else {
    kept = PunchHoles(exact, o.hole_fraction, &holes);
    scanned.vertices = exact.vertices;
    scanned.faces.reserve(3 * kept.size());
    for (uint32_t f : kept) {
      for (int k = 0; k < 3; ++k) scanned.faces.push_back(exact.faces[3 * f + k]);
    }
    b.builder.ShrinkDetachedPatches(0.97, &scanned);
    Random vnoise = StreamRandom(o.seed, kVertexNoise);
    for (float& v : scanned.vertices) v += static_cast<float>(vnoise.Normal(o.vertex_noise_m));
  }
  WritePly(scanned, scan.mesh_path);

  // 4. The scan as registered: noisy poses.
  Scan registered = scan;
  Random pnoise = StreamRandom(o.seed, kPoseNoise);
  for (auto* list : {&registered.panoramas, &registered.images}) {
    for (auto& cam : *list) {
      cam.world_from_camera =
          PerturbPose(cam.world_from_camera, o.pose_noise_m, o.pose_noise_deg, &pnoise);
    }
  }
  const std::string gt_path = (fs::path(out_dir) / "gt.db").string();
  const std::string distractors_path = (fs::path(out_dir) / "distractors.json").string();
  WriteDistractors(b, kept, distractors_path);
  WritePlan(b, bo, (fs::path(out_dir) / "plan.json").string());
  registered.ground_truth_db = gt_path;
  registered.ground_truth_distractors = distractors_path;
  for (const char* suffix : {"", "-wal", "-shm"}) fs::remove(gt_path + suffix);
  WriteScan(registered);

  // 5. Ground truth, with the true poses.
  SynthResult result;
  auto db = db::Database::Open(gt_path);
  db::StageScope scope(*db, "synth", {});  // a new file: nothing to clear
  scope.ClearOutputs();
  const int64_t building_id = WriteScanRows(*db, scan, scanned);
  const std::vector<int64_t> room_ids = WriteTruthFloorsAndRooms(*db, building_id, b, bo, o.floors);

  // Objects: box and surface area from the exact geometry.
  std::vector<std::vector<uint32_t>> object_faces(b.objects.size());
  for (size_t f = 0; f < tags.size(); ++f) {
    if (tags[f].object != 0) object_faces[tags[f].object - 1].push_back(static_cast<uint32_t>(f));
  }
  std::vector<int64_t> object_ids;
  db::Statement insert_object = db->Prepare(sql::kInsertObject);
  for (size_t k = 0; k < b.objects.size(); ++k) {
    const Mesh::Extent e = exact.FaceSetExtent(object_faces[k]);
    const Vector3d c = e.box.center(), s = e.box.sizes();
    insert_object.Run(building_id, room_ids[b.objects[k].room], b.objects[k].cls, c.x(), c.y(),
                      c.z(), s.x(), s.y(), s.z(), e.area);
    object_ids.push_back(db->LastInsertRowId());
  }
  db::Statement insert_face = db->Prepare(sql::kInsertFaceSegment);
  for (size_t f = 0; f < kept.size(); ++f) {
    const auto& t = tags[kept[f]];
    std::optional<int64_t> object;
    if (t.object) object = object_ids[t.object - 1];
    insert_face.Run(static_cast<int64_t>(f), object, room_ids[t.room - 1]);
  }
  {  // the structure as built: which faces are walls, floors and ceilings
    std::vector<StructureClass> structure(kept.size(), StructureClass::kNone);
    for (size_t f = 0; f < kept.size(); ++f) {
      const auto& t = tags[kept[f]];
      if (t.kind == synth::SurfaceKind::kStructure) structure[f] = t.structure;
    }
    db::WriteFaceStructure(*db, structure, "ground_truth");
  }
  db::Statement update_camera_room = db->Prepare(sql::kUpdateCameraRoom);
  db::Statement insert_instance = db->Prepare(sql::kInsertPanoInstance);
  std::vector<const ScanCamera*> cameras;
  for (const ScanCamera& cam : scan.panoramas) cameras.push_back(&cam);
  for (const ScanCamera& cam : scan.images) cameras.push_back(&cam);
  for (size_t c = 0; c < cameras.size(); ++c) {
    update_camera_room.Run(building_id, room_ids[camera_room[c]], cameras[c]->name);
    for (const auto& [label, rle] : instances[c]) {
      int x, y, w, h;
      rle.BoundingBox(&x, &y, &w, &h);
      insert_instance.Run(building_id, cameras[c]->name, b.objects[label - 1].cls,
                          static_cast<int64_t>(rle.Area()), x, y, w, h, RleToString(rle),
                          object_ids[label - 1]);
    }
  }
  scope.Commit(o.ToJson(), static_cast<int64_t>(b.rooms.size() + b.objects.size() + kept.size()),
               std::to_string(b.rooms.size()) + " rooms, " + std::to_string(b.objects.size()) +
                   " objects, " + std::to_string(scan.panoramas.size()) + " panoramas, " +
                   std::to_string(scan.images.size()) + " images (ground truth)");

  result.floors = static_cast<size_t>(o.floors);
  result.rooms = b.rooms.size();
  result.objects = b.objects.size();
  result.panoramas = scan.panoramas.size();
  result.images = scan.images.size();
  result.faces = kept.size();
  result.gt_db = gt_path;
  return result;
}

}  // namespace sg3d
