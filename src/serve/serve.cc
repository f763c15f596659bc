#include "serve/serve.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/stat.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <random>
#include <set>
#include <sstream>
#include <thread>
#include <vector>

#include "db/database.h"
#include "db/mesh_store.h"
#include "db/readers.h"
#include "edits/edit.h"
#include "edits/merge.h"
#include "framing/frame_sampler.h"
#include "framing/image_io.h"
#include "pipeline/review.h"
#include "plot/check.h"
#include "plot/plot.h"
#include "query/scene_query.h"
#include "sql/serve_sql.h"
#include "sql/serve_web.h"
#include "util/checksum.h"
#include "util/error.h"
#include "util/json_fields.h"
#include "util/rle.h"

// Last: <resolv.h>, which httplib includes, defines _res, a name Eigen's headers use.
#include <httplib.h>

namespace sg3d {

namespace {

using Json = nlohmann::ordered_json;
namespace fs = std::filesystem;

// A failed request: its HTTP status and one line of JSON, {"error": "..."}.
// Workers serving requests side by side (httplib's pool); slow clients hold one each until the
// read deadline.
constexpr size_t kWorkers = 32;

struct HttpError {
  int status;
  std::string message;
};

// The row's columns by name; blobs are left out.
Json RowJson(const db::Statement& s) {
  Json row = Json::object();
  for (int c = 0; c < s.ColumnCount(); ++c) {
    switch (s.ColumnType(c)) {
      case 1:
        row[s.ColumnName(c)] = s.Int(c);
        break;
      case 2:
        row[s.ColumnName(c)] = s.Double(c);
        break;
      case 3:
        row[s.ColumnName(c)] = s.Text(c);
        break;
      case 5:
        row[s.ColumnName(c)] = nullptr;
        break;
      default:
        break;
    }
  }
  return row;
}

template <typename... Args>
Json Rows(db::Database& db, std::string_view sql, const Args&... args) {
  db::Statement s = db.Prepare(sql);
  s.BindAll(args...);
  Json out = Json::array();
  while (s.Step()) out.push_back(RowJson(s));
  return out;
}

template <typename... Args>
Json OneRow(db::Database& db, std::string_view sql, const std::string& what, const Args&... args) {
  db::Statement s = db.Prepare(sql);
  s.BindAll(args...);
  if (!s.Step()) throw HttpError{404, "no " + what};
  return RowJson(s);
}

std::vector<std::string> Names(db::Database& db, std::string_view sql) {
  db::Statement s = db.Prepare(sql);
  std::vector<std::string> out;
  while (s.Step()) out.push_back(s.Text(0));
  return out;
}

Json Point(const Eigen::Vector2d& p) { return {p.x(), p.y()}; }

Json Points(const std::vector<Eigen::Vector2d>& points) {
  Json out = Json::array();
  for (const Eigen::Vector2d& p : points) {
    out.push_back(std::round(p.x() * 1000) / 1000);
    out.push_back(std::round(p.y() * 1000) / 1000);
  }
  return out;
}

// SVG path data in world metres with y negated (so that north is up in SVG's y-down frame), to
// the centimetre: closed rings (plot's FloorOutline, WallOutline), to be filled even-odd.
std::string RingsPath(const std::vector<std::vector<Eigen::Vector2d>>& rings) {
  std::string d;
  char b[64];
  for (const auto& ring : rings) {
    for (size_t j = 0; j < ring.size(); ++j) {
      std::snprintf(b, sizeof b, "%c%.2f %.2f", j ? 'L' : 'M', ring[j].x(), -ring[j].y());
      d += b;
    }
    d += 'Z';
  }
  return d;
}

std::string Base64(const std::string& bytes) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    uint32_t v = static_cast<uint8_t>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) v |= static_cast<uint8_t>(bytes[i + 1]) << 8;
    if (i + 2 < bytes.size()) v |= static_cast<uint8_t>(bytes[i + 2]);
    out += k[(v >> 18) & 63];
    out += k[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? k[(v >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? k[v & 63] : '=';
  }
  return out;
}

int64_t IdOf(const httplib::Request& req, int group = 1) {
  try {
    return std::stoll(req.matches[group].str());
  } catch (const std::exception&) {
    throw HttpError{400, "the id in the path is out of range"};
  }
}

// A number from the query string, within [lo, hi]; `fallback` when absent.
double Param(const httplib::Request& req, const std::string& name, double fallback, double lo,
             double hi) {
  if (!req.has_param(name)) return fallback;
  const std::string text = req.get_param_value(name);
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (text.empty() || *end != '\0' || !(v >= lo && v <= hi)) {
    std::ostringstream m;
    m << name << ": expected a number in [" << lo << ", " << hi << "], got '" << text << "'";
    throw HttpError{400, m.str()};
  }
  return v;
}

std::string RandomToken() {
  std::random_device rd;
  std::string out;
  static const char* hex = "0123456789abcdef";
  for (int i = 0; i < 32; ++i) out += hex[rd() % 16];
  return out;
}

}  // namespace

struct Server::Impl {
  ServeOptions options;
  std::unique_ptr<db::Database> db;
  std::unique_ptr<query::SceneQuery> query;
  std::mutex mutex;  // one request at a time reads or writes the connection
  httplib::Server http;
  int port = 0;
  // The mesh as /api/mesh sends it, made on first use and again when the data change.
  std::string mesh_bytes;
  std::pair<int64_t, int64_t> mesh_version{-1, -1};  // others' commits, this connection's changes
  std::string MeshBytes();
  // The panorama last sampled, kept for the next pinhole view of the same camera.
  int64_t pano_id = -1;
  Image8 pano;
  // The read deadline (Watch): connections whose request has reached its handler, by the
  // client's port; the watchdog thread and its stop flag.
  std::mutex handling_mutex;
  std::set<ino_t> handling;  // by the socket's inode (ConnectionSocket)
  std::atomic<bool> stopping{false};
  std::thread watchdog;
  void Watch();
  std::optional<ino_t> ConnectionSocket(const std::string& address, int port);

  struct Content {
    std::string body, type;
  };
  httplib::Server::Handler Respond(bool write,
                                   std::function<Content(const httplib::Request&)> handler);
  httplib::Server::Handler RespondJson(bool write,
                                       std::function<Json(const httplib::Request&)> handler);
  void Routes();
  void FileRoutes();
  void ReadRoutes();
  void EditRoutes();
  void Check(const httplib::Request& req, bool write) const;
  Json Overview();
  Json Plan(int number);
  Json Object(int64_t id);
  Json Room(int64_t id);
  Json Camera(int64_t id);
  Json Instances(int64_t camera, const std::string& stage);
  Json View(int64_t camera, const httplib::Request& req);
  Json View(const db::PanoramaRow& cam, const FrameSpec& f);
  // The camera's row with its model (a posed pinhole camera's lens); 404 for no such camera.
  db::PanoramaRow CameraRow(int64_t camera);
  // The paper's verification view of an object: from the panorama whose final instance of it
  // is largest, a square frame centred on its box, wide enough for the whole box and 20 % more.
  Json Crop(int64_t object, const httplib::Request& req);
  Json Edit(const Json& body);
  Json Merge(const Json& body);
  Json SplitOff(const Json& body);
  Json DrawnMask(const Json& body);
  Json Undo(const Json& body);
};

// Every request: the Host header names this server (DNS rebinding), and an edit comes from
// this page (its Origin, if any, is ours; its token is this run's; its body is JSON).
void Server::Impl::Check(const httplib::Request& req, bool write) const {
  const std::string host = req.get_header_value("Host");
  const std::string p = ":" + std::to_string(port);
  const bool local = host == "127.0.0.1" + p || host == "localhost" + p ||
                     host == options.host + p || host == "[::1]" + p;
  if (!local) throw HttpError{403, "the Host header '" + host + "' is not this server's"};
  if (!write) return;
  if (!options.edit) {
    throw HttpError{403, "the database is open read-only: start sg3d serve with --edit"};
  }
  const std::string origin = req.get_header_value("Origin");
  if (!origin.empty() && origin != "http://" + host) {
    throw HttpError{403, "cross-site request refused (Origin " + origin + ")"};
  }
  if (req.get_header_value("Sec-Fetch-Site") == "cross-site") {
    throw HttpError{403, "cross-site request refused"};
  }
  if (req.get_header_value("X-SG3D-Token") != options.token) {
    throw HttpError{403, "missing or wrong X-SG3D-Token (printed when sg3d serve started)"};
  }
  if (req.get_header_value("Content-Type").rfind("application/json", 0) != 0) {
    throw HttpError{415, "an edit's body must be application/json"};
  }
}

Json Server::Impl::Overview() {
  Json j;
  db::Statement b = db->Prepare(sql::kServeBuilding);
  j["building"] = b.Step() ? RowJson(b) : Json();
  j["floors"] = Rows(*db, sql::kServeFloors);
  j["rooms_by_category"] = Rows(*db, sql::kServeRoomsByCategory);
  j["objects_by_class"] = Rows(*db, sql::kServeObjectsByClass);
  j["stages"] = Rows(*db, sql::kServeStages);
  j["progress"] = OneRow(*db, sql::kServeProgress, "progress");
  j["edit"] = options.edit;
  j["database"] = db->path();
  return j;
}

Json Server::Impl::Plan(int number) {
  const FloorPlan plan = ReadFloorPlan(*db, number);
  Json j = {{"building", plan.building},
            {"number", plan.number},
            {"bounds",
             {plan.bounds.min().x(), plan.bounds.min().y(), plan.bounds.max().x(),
              plan.bounds.max().y()}}};
  auto rgb = [](const std::array<int, 3>& c) {
    char b[8];
    std::snprintf(b, sizeof b, "#%02x%02x%02x", c[0], c[1], c[2]);
    return std::string(b);
  };
  j["rooms"] = Json::array();
  for (const PlanRoom& r : plan.rooms) {
    j["rooms"].push_back({{"id", r.id},
                          {"name", r.name},
                          {"category", r.category.empty() ? Json() : Json(r.category)},
                          {"confidence", r.confidence ? Json(*r.confidence) : Json()},
                          {"colour", rgb(CategoryRgb(r.category))},
                          {"floor_path", RingsPath(FloorOutline(r.floor))},
                          {"wall_path", RingsPath(WallOutline(r.walls))},
                          {"label_at", r.label_at ? Point(*r.label_at) : Json()}});
  }
  j["objects"] = Json::array();
  for (const PlanObject& o : plan.objects) {
    std::vector<Eigen::Vector2d> corners(o.corners.begin(), o.corners.end());
    j["objects"].push_back({{"id", o.id},
                            {"class", o.cls},
                            {"centre", Point(o.centre)},
                            {"corners", Points(corners)},
                            {"colour", rgb(InstanceRgb(o.id))}});
  }
  j["cameras"] = Json::array();
  for (const PlanCamera& c : plan.cameras) {
    j["cameras"].push_back(
        {{"id", c.id}, {"name", c.name}, {"at", Point(c.at)}, {"forward", Point(c.forward)}});
  }
  return j;
}

Json Server::Impl::Object(int64_t id) {
  Json j;
  j["object"] = OneRow(*db, sql::kServeObject, "object " + std::to_string(id), id);
  if (!j["object"]["room_id"].is_null()) {
    j["room"] = OneRow(*db, sql::kServeRoom, "room", j["object"]["room_id"].get<int64_t>());
  }
  j["relations"] = Rows(*db, sql::kServeObjectRelations, id);
  {
    db::Statement a = db->Prepare(sql::kServeAffordances);
    a.BindAll(id);
    j["affordances"] = Json::array();
    while (a.Step()) j["affordances"].push_back(a.Text(0));
  }
  j["attributes"] = Rows(*db, sql::kServeNodeAttributes, "object", id);
  j["changes"] = Rows(*db, sql::kServeNodeChanges, "object", id);
  j["cameras"] = Rows(*db, sql::kServeObjectCameras, id);
  j["nearby"] = Rows(*db, sql::kServeObjectsNearby, id);
  return j;
}

Json Server::Impl::Room(int64_t id) {
  Json j;
  j["room"] = OneRow(*db, sql::kServeRoom, "room " + std::to_string(id), id);
  j["objects"] = Rows(*db, sql::kServeRoomObjects, id);
  j["cameras"] = Rows(*db, sql::kServeRoomCameras, id);
  j["rooms"] = Rows(*db, sql::kServeRoomPairs, id);
  j["attributes"] = Rows(*db, sql::kServeNodeAttributes, "room", id);
  j["changes"] = Rows(*db, sql::kServeNodeChanges, "room", id);
  j["nearby"] = Rows(*db, sql::kServeRoomsNearby, id);
  return j;
}

Json Server::Impl::Camera(int64_t id) {
  Json j;
  j["camera"] = OneRow(*db, sql::kServeCamera, "camera " + std::to_string(id), id);
  j["stages"] = Rows(*db, sql::kServeCameraStages, id);
  j["attributes"] = Rows(*db, sql::kServeNodeAttributes, "camera", id);
  return j;
}

// The camera's instances of a stage, masks as uncompressed COCO counts (column-major runs,
// starting with background) for the page to paint.
Json Server::Impl::Instances(int64_t camera, const std::string& stage) {
  if (stage != "aggregate" && stage != "project" && stage != "ground_truth") {
    throw HttpError{400, "stage: expected aggregate, project or ground_truth, got '" + stage + "'"};
  }
  OneRow(*db, sql::kServeCamera, "camera " + std::to_string(camera), camera);
  db::Statement s = db->Prepare(sql::kServeCameraInstances);
  s.BindAll(camera, stage);
  Json out = Json::array();
  while (s.Step()) {
    const Rle rle =
        RleFromString(s.Text(5), static_cast<int>(s.Int(7)), static_cast<int>(s.Int(6)));
    out.push_back({{"id", s.Int(0)},
                   {"object_id", s.IsNull(1) ? Json() : Json(s.Int(1))},
                   {"class", s.Text(2)},
                   {"score", s.IsNull(3) ? Json() : Json(s.Double(3))},
                   {"area", s.Int(4)},
                   {"counts", rle.counts}});
  }
  return {{"stage", stage}, {"instances", out}};
}

// A pinhole view at a panorama's centre: its pixels sampled from the panorama as the frame stage
// samples them, and each object's visible and amodal masks from the query layer. A posed
// pinhole camera's view is its own image (yaw, pitch and fov do not apply).
Json Server::Impl::View(int64_t camera, const httplib::Request& req) {
  const db::PanoramaRow row = CameraRow(camera);
  if (row.pinhole) return View(row, ImageTiles(*row.pinhole, "whole").front());
  FrameSpec f;
  f.yaw_deg = Param(req, "yaw", 0, -360, 360);
  f.pitch_deg = Param(req, "pitch", 0, -89, 89);
  f.fov_deg = Param(req, "fov", 90, 10, 150);
  f.size = static_cast<int>(Param(req, "size", 480, 32, 1600));
  return View(row, f);
}

Json Server::Impl::Crop(int64_t object, const httplib::Request& req) {
  db::Statement cam = db->Prepare(sql::kServeObjectCameras);
  cam.BindAll(object);
  if (!cam.Step())
    throw HttpError{404,
                    "object " + std::to_string(object) + " is in no panorama's final instances"};
  const int64_t camera = cam.Int(0);
  db::Statement box = db->Prepare(sql::kServeObjectBox);
  box.BindAll(object);
  if (!box.Step())
    throw HttpError{404,
                    "object " + std::to_string(object) + " has no box (run the relations stage)"};
  const Eigen::AlignedBox3d b(Eigen::Vector3d(box.Double(0), box.Double(1), box.Double(2)),
                              Eigen::Vector3d(box.Double(3), box.Double(4), box.Double(5)));
  // On a posed pinhole image, the verification view is the tile of it over the object's box
  // (as export's crops), or the image itself where the box is out of it.
  const db::PanoramaRow row = CameraRow(camera);
  const Pose pose = query->StoredCamera(camera).world_from_camera;
  const FrameSpec f = row.pinhole
                          ? ImageCropFrame(pose, *row.pinhole, b)
                                .value_or(ImageTiles(*row.pinhole, "whole").front())
                          : CropFrame(pose, b, static_cast<int>(Param(req, "size", 480, 32, 1600)));
  Json j = View(row, f);
  j["camera"] = camera;
  j["object"] = object;
  return j;
}

db::PanoramaRow Server::Impl::CameraRow(int64_t camera) {
  for (db::PanoramaRow& p : db::ReadCameraImages(*db)) {
    if (p.id == camera) return std::move(p);
  }
  throw HttpError{404, "no camera with id " + std::to_string(camera)};
}

Json Server::Impl::View(const db::PanoramaRow& cam, const FrameSpec& f) {
  const int64_t camera = cam.id;
  if (pano_id != camera) {
    ReadPanoramaImage(cam, &this->pano);
    pano_id = camera;
  }
  FrameSampler sampler(this->pano.width, this->pano.height);
  sampler.Prepare({f});
  sampler.SetPanorama(this->pano);
  Image8 frame;
  sampler.SampleColor(f, &frame);
  const query::CameraSpec spec = query::FrameCamera(query->StoredCamera(camera).world_from_camera,
                                                    f.PanoFromFrame(), f.Model());
  Json objects = Json::array();
  for (const query::VisibilityRow& row : query->Visibility(spec)) {
    if (row.visible_pixels <= 0) continue;
    objects.push_back(
        {{"id", row.object_id},
         {"class", row.cls},
         {"visible_pixels", row.visible_pixels},
         {"amodal_pixels", row.amodal_pixels},
         {"occluded_fraction", row.occluded_fraction},
         {"visible", query->Mask(spec, row.object_id, query::MaskKind::kVisible).counts},
         {"amodal", query->Mask(spec, row.object_id, query::MaskKind::kAmodal).counts},
         {"colour", [&] {
            const auto c = InstanceRgb(row.object_id);
            return Json::array({c[0], c[1], c[2]});
          }()}});
  }
  Json j = {
      {"camera", camera},     {"width", f.Width()},
      {"height", f.Height()}, {"yaw", f.yaw_deg},
      {"pitch", f.pitch_deg}, {"fov", f.fov_deg},
      {"size", f.size},       {"image", "data:image/jpeg;base64," + Base64(EncodeJpeg(frame, 88))},
      {"objects", objects}};
  // A posed image's view is a tile of it: what a drawn mask's request names (POST /api/mask).
  if (f.tile) j["tile"] = {f.tile->x0, f.tile->y0, f.Width(), f.Height()};
  return j;
}

// The mesh for the 3D view, little-endian: "SG3M", vertex count V, face count F, 1 if vertex
// colours follow (uint32 each); V × 3 float32 positions (world m); F × 3 uint32 vertex indices;
// F int32 object ids and F int32 room ids (-1: none); V × 3 uint8 colours, if any.
std::string Server::Impl::MeshBytes() {
  const std::pair<int64_t, int64_t> version{db->DataVersion(), db->TotalChanges()};
  if (version == mesh_version && !mesh_bytes.empty()) return mesh_bytes;
  const Mesh mesh = db::ReadMesh(*db);
  const uint32_t v = static_cast<uint32_t>(mesh.NumVertices());
  const uint32_t f = static_cast<uint32_t>(mesh.NumFaces());
  std::vector<int32_t> object(f, -1), room(f, -1);
  db::Statement s = db->Prepare(sql::kServeMeshLabels);
  while (s.Step()) {
    const int64_t face = s.Int(0);
    if (face < 0 || face >= f) continue;
    if (!s.IsNull(1)) object[face] = static_cast<int32_t>(s.Int(1));
    if (!s.IsNull(2)) room[face] = static_cast<int32_t>(s.Int(2));
  }
  const uint32_t colours = mesh.vertex_colors.size() == 3 * static_cast<size_t>(v) ? 1 : 0;
  std::string out = "SG3M";
  auto put = [&](const void* data, size_t bytes) {
    out.append(static_cast<const char*>(data), bytes);
  };
  put(&v, 4), put(&f, 4), put(&colours, 4);
  put(mesh.vertices.data(), mesh.vertices.size() * sizeof(float));
  put(mesh.faces.data(), mesh.faces.size() * sizeof(uint32_t));
  put(object.data(), object.size() * 4);
  put(room.data(), room.size() * 4);
  if (colours) put(mesh.vertex_colors.data(), mesh.vertex_colors.size());
  mesh_bytes = std::move(out);
  mesh_version = version;
  return mesh_bytes;
}

// {"node_type", "id", "key", "value"}: value null clears the column.
Json Server::Impl::Edit(const Json& body) {
  if (!body.is_object() || !body.contains("node_type") || !body["node_type"].is_string() ||
      !body.contains("id") || !body["id"].is_number_integer() || !body.contains("key") ||
      !body["key"].is_string() || !body.contains("value") ||
      !(body["value"].is_string() || body["value"].is_null())) {
    throw HttpError{400,
                    "expected {\"node_type\": text, \"id\": integer, \"key\": text, \"value\": "
                    "text or null}"};
  }
  edits::Edit e;
  e.node_type = body["node_type"];
  e.id = body["id"];
  e.key = body["key"];
  e.clear = body["value"].is_null();
  if (!e.clear) e.value = body["value"];
  e.changed_by = options.user;
  edits::ApplyEdit(*db, e);
  return {{"ok", true}, {"changes", Rows(*db, sql::kServeNodeChanges, e.node_type, e.id)}};
}

// {"node_type", "kept", "merged"}: the merged node's faces and what hangs on it go to the kept
// one (pipeline/review.h), with the attributes and relations stages run again.
Json Server::Impl::Merge(const Json& body) {
  if (!body.is_object() || !body.contains("node_type") || !body["node_type"].is_string() ||
      !body.contains("kept") || !body["kept"].is_number_integer() || !body.contains("merged") ||
      !body["merged"].is_number_integer()) {
    throw HttpError{400,
                    "expected {\"node_type\": \"object\" or \"room\", \"kept\": integer, "
                    "\"merged\": integer}"};
  }
  const edits::Merge m{body["node_type"], body["kept"], body["merged"], options.user};
  Json reran = Json::array();
  const int64_t change =
      MergeNodes(*db, m, [&reran](const std::string& line) { reran.push_back(line); });
  return {{"ok", true},
          {"change", change},
          {"reran", reran},
          {"changes", Rows(*db, sql::kServeNodeChanges, m.node_type, m.kept)}};
}

// {"object": id, "faces": [id or [first, last], ...], "class": text (optional)}: the faces
// become a new object (pipeline/review.h), with the attributes and relations stages run again.
Json Server::Impl::SplitOff(const Json& body) {
  constexpr size_t kMaxFaces = 10'000'000;  // a bound on what a request may make us hold
  const char* expected =
      "expected {\"object\": integer, \"faces\": [face id or [first, last], ...], \"class\": "
      "text (optional)}";
  if (!body.is_object() || !body.contains("object") || !body["object"].is_number_integer() ||
      !body.contains("faces") || !body["faces"].is_array() ||
      (body.contains("class") && !body["class"].is_string())) {
    throw HttpError{400, expected};
  }
  edits::Split split;
  split.object = body["object"];
  split.cls = body.value("class", "");
  split.changed_by = options.user;
  for (const Json& f : body["faces"]) {
    if (f.is_number_integer()) {
      split.faces.push_back(f);
    } else if (f.is_array() && f.size() == 2 && f[0].is_number_integer() &&
               f[1].is_number_integer() && f[0] <= f[1]) {
      for (int64_t k = f[0]; k <= f[1].get<int64_t>() && split.faces.size() <= kMaxFaces; ++k) {
        split.faces.push_back(k);
      }
    } else {
      throw HttpError{400, expected};
    }
    if (split.faces.size() > kMaxFaces) throw HttpError{413, "more than 10 M faces"};
  }
  Json reran = Json::array();
  const auto [change, made] =
      SplitObject(*db, split, [&reran](const std::string& line) { reran.push_back(line); });
  return {{"ok", true}, {"change", change}, {"object", made}, {"reran", reran}};
}

// A mask drawn on a view (edits/reshape.h): {"object": id, or null with "class" for a new
// object, "camera": id, the view ("yaw", "pitch", "fov", "size" on a panorama; "tile": [x0, y0,
// width, height] of a posed image), "runs": row-major run lengths over the view's pixels,
// starting with undrawn ones}. The faces it covers become the object's, those of its own the
// view shows outside it no object's.
Json Server::Impl::DrawnMask(const Json& body) {
  const char* expected =
      "expected {\"object\": integer or null, \"class\": text (a new object), \"camera\": "
      "integer, \"yaw\", \"pitch\", \"fov\", \"size\": numbers or \"tile\": [x0, y0, width, "
      "height], \"runs\": [run lengths, row-major, from undrawn]}";
  if (!body.is_object() || !body.contains("camera") || !body["camera"].is_number_integer() ||
      !body.contains("runs") || !body["runs"].is_array() ||
      (body.contains("object") && !body["object"].is_null() &&
       !body["object"].is_number_integer()) ||
      (body.contains("class") && !body["class"].is_string())) {
    throw HttpError{400, expected};
  }
  const db::PanoramaRow row = CameraRow(body["camera"]);
  auto number = [&](const char* key, double fallback, double lo, double hi) {
    if (!body.contains(key)) return fallback;
    if (!body[key].is_number() ||
        !(body[key].get<double>() >= lo && body[key].get<double>() <= hi)) {
      std::ostringstream m;
      m << key << ": expected a number in [" << lo << ", " << hi << "]";
      throw HttpError{400, m.str()};
    }
    return body[key].get<double>();
  };
  FrameSpec f;
  if (row.pinhole) {
    const Json& t = body.value("tile", Json());
    if (!t.is_array() || t.size() != 4 ||
        !std::all_of(t.begin(), t.end(), [](const Json& v) { return v.is_number_integer(); })) {
      throw HttpError{400, "tile: expected [x0, y0, width, height] of the camera's image"};
    }
    const int x0 = t[0], y0 = t[1], w = t[2], h = t[3];
    if (x0 < 0 || y0 < 0 || w < 1 || h < 1 || x0 + w > row.width || y0 + h > row.height) {
      throw HttpError{400, "tile: not within the camera's " + std::to_string(row.width) + " × " +
                               std::to_string(row.height) + " image"};
    }
    f.tile = FrameSpec::Tile{x0, y0, row.pinhole->Crop(x0, y0, w, h)};
  } else {
    f.yaw_deg = number("yaw", 0, -360, 360);
    f.pitch_deg = number("pitch", 0, -89, 89);
    f.fov_deg = number("fov", 90, 10, 150);
    f.size = static_cast<int>(number("size", 480, 32, 1600));
  }
  std::vector<int64_t> runs;
  for (const Json& run : body["runs"]) {
    if (!run.is_number_integer()) {
      throw HttpError{400, "runs: expected run lengths (integers), got " + run.dump()};
    }
    runs.push_back(run.get<int64_t>());
  }
  const std::vector<uint8_t> mask = MaskFromRuns(runs, f.Height(), f.Width(), "runs");
  edits::Reshape reshape;
  reshape.object = body.value("object", Json()).is_null() ? 0 : body["object"].get<int64_t>();
  reshape.cls = body.value("class", "");
  if (reshape.object == 0 && reshape.cls.empty()) {
    throw HttpError{400, "class: a new object (object null) needs its class"};
  }
  if (reshape.object != 0) reshape.cls.clear();
  reshape.changed_by = options.user;
  const query::CameraSpec spec = query::FrameCamera(query->StoredCamera(row.id).world_from_camera,
                                                    f.PanoFromFrame(), f.Model());
  Json reran = Json::array();
  const auto [change, object] =
      DrawMask(*db, reshape, spec.world_from_camera, spec.Pinhole(), mask,
               [&reran](const std::string& line) { reran.push_back(line); });
  return {{"ok", true}, {"change", change}, {"object", object}, {"reran", reran}};
}

// {"change": id}: a column takes back its value from before that change, a merge is undone, the
// undo of a merge merges again; each itself a change.
Json Server::Impl::Undo(const Json& body) {
  if (!body.is_object() || !body.contains("change") || !body["change"].is_number_integer()) {
    throw HttpError{400, "expected {\"change\": integer}"};
  }
  Json reran = Json::array();
  const auto [type, id] = UndoChange(*db, body["change"].get<int64_t>(), options.user + " (undo)",
                                     [&reran](const std::string& line) { reran.push_back(line); });
  return {{"ok", true}, {"node_type", type}, {"id", id}, {"reran", reran}};
}

namespace {

// The process's connected sockets (/proc/self/fd): each one's inode (unique while it exists)
// and its client's address and port. Listening sockets have no peer and are left out.
struct ConnectedSocket {
  int fd;
  ino_t inode;
  std::string address;
  int port;
};
std::vector<ConnectedSocket> ConnectedSockets() {
  std::vector<ConnectedSocket> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/proc/self/fd", ec)) {
    int fd = -1;
    try {
      fd = std::stoi(e.path().filename().string());
    } catch (const std::exception&) {
      continue;
    }
    struct stat st;
    if (::fstat(fd, &st) != 0 || !S_ISSOCK(st.st_mode)) continue;
    sockaddr_storage peer{};
    socklen_t len = sizeof peer;
    if (::getpeername(fd, reinterpret_cast<sockaddr*>(&peer), &len) != 0) continue;
    char text[INET6_ADDRSTRLEN] = "";
    int port = -1;
    if (peer.ss_family == AF_INET) {
      const auto* a = reinterpret_cast<sockaddr_in*>(&peer);
      ::inet_ntop(AF_INET, &a->sin_addr, text, sizeof text);
      port = ntohs(a->sin_port);
    } else if (peer.ss_family == AF_INET6) {
      const auto* a = reinterpret_cast<sockaddr_in6*>(&peer);
      ::inet_ntop(AF_INET6, &a->sin6_addr, text, sizeof text);
      port = ntohs(a->sin6_port);
    }
    if (port >= 0) out.push_back({fd, st.st_ino, text, port});
  }
  return out;
}

}  // namespace

// The socket of the connection a request came on, by its client's address and port.
std::optional<ino_t> Server::Impl::ConnectionSocket(const std::string& address, int port) {
  for (const ConnectedSocket& c : ConnectedSockets()) {
    if (c.port == port && c.address == address) return c.inode;
  }
  return std::nullopt;
}

// Every handler: the checks, one request at a time on the connection, the page's security
// headers, and errors as one line of JSON with a 4xx (5xx for a broken invariant).
httplib::Server::Handler Server::Impl::Respond(
    bool write, std::function<Content(const httplib::Request&)> handler) {
  return [this, write, handler](const httplib::Request& req, httplib::Response& res) {
    res.set_header("Content-Security-Policy",
                   "default-src 'self'; img-src 'self' data:; style-src 'self'");
    res.set_header("X-Content-Type-Options", "nosniff");
    auto fail = [&res](int status, const std::string& message) {
      res.status = status;
      res.set_content(Json({{"error", message}}).dump(), "application/json");
    };
    if (const std::optional<ino_t> socket = ConnectionSocket(req.remote_addr, req.remote_port)) {
      std::lock_guard<std::mutex> lock(handling_mutex);
      handling.insert(*socket);  // read whole: the deadline no longer applies
    }
    try {
      Check(req, write);
      Content c;
      {
        std::lock_guard<std::mutex> lock(mutex);
        c = handler(req);
      }
      res.set_content(std::move(c.body), c.type);
    } catch (const HttpError& e) {
      fail(e.status, e.message);
    } catch (const Error& e) {
      const std::string m = e.what();
      fail(m.find(": no ") != std::string::npos ? 404 : 400, m);
    } catch (const std::exception& e) {
      fail(500, std::string("internal error: ") + e.what());
    }
  };
}

httplib::Server::Handler Server::Impl::RespondJson(
    bool write, std::function<Json(const httplib::Request&)> handler) {
  return Respond(write, [handler](const httplib::Request& req) {
    return Content{handler(req).dump(), "application/json"};
  });
}

namespace {

// A whole file, or 404 naming it.
std::string ReadWholeFile(const std::string& path, const std::string& what) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw HttpError{404, path + ": cannot read " + what};
  std::ostringstream bytes;
  bytes << in.rdbuf();
  return bytes.str();
}

Json BodyOf(const httplib::Request& req) {
  const Json j = Json::parse(req.body, json_fields::DepthLimit<Json>("the request body"), false);
  if (j.is_discarded()) throw HttpError{400, "the body is not JSON"};
  return j;
}

}  // namespace

// The page, its script and style, three.js, and the files the API serves whole.
void Server::Impl::FileRoutes() {
  auto page = [this](std::string_view text, const char* type) {
    return Respond(false, [text, type](const httplib::Request&) {
      return Content{std::string(text), type};
    });
  };
  http.Get("/", page(sql::kIndex, "text/html; charset=utf-8"));
  http.Get("/app.js", page(sql::kApp, "text/javascript; charset=utf-8"));
  http.Get("/style.css", page(sql::kStyle, "text/css; charset=utf-8"));
  // The camera's own image: the one file a request can reach, by the path ingest stored.
  http.Get(R"(/api/cameras/(\d+)/image)", Respond(false, [this](const httplib::Request& req) {
             const Json c = OneRow(*db, sql::kServeCameraImage, "camera", IdOf(req));
             if (!c["image_path"].is_string()) throw HttpError{404, "the camera has no image"};
             const std::string path = c["image_path"];
             const bool png = path.size() > 4 && path.substr(path.size() - 4) == ".png";
             // Only the bytes ingest read: a file replaced since (by another image, a symlink
             // to a text file) is refused, checked on the bytes that would be sent.
             std::string bytes = ReadWholeFile(path, "the camera's image");
             const std::string expected = c["image_checksum"];
             if (!expected.empty()) {
               Fnv1a64 h;
               h.Update(bytes.data(), bytes.size());
               if (h.HexDigest() != expected) {
                 throw HttpError{409, path + ": the file changed since ingest; not served"};
               }
             }
             return Content{std::move(bytes), png ? "image/png" : "image/jpeg"};
           }));
  http.Get("/api/mesh", Respond(false, [this](const httplib::Request&) {
             return Content{MeshBytes(), "application/octet-stream"};
           }));
  // three.js, as scripts/fetch-web cached it: a fixed file, not a path from the request.
  http.Get("/vendor/three.module.js", Respond(false, [this](const httplib::Request&) {
             return Content{ReadWholeFile(options.web_dir + "/three.module.min.js",
                                          "three.js (run scripts/fetch-web)"),
                            "text/javascript; charset=utf-8"};
           }));
}

// The read API: the graph's nodes, lists, plans, views and changes as JSON.
void Server::Impl::ReadRoutes() {
  auto json = [this](auto handler) { return RespondJson(false, handler); };
  http.Get("/api/overview", json([this](const auto&) { return Overview(); }));
  http.Get("/api/vocabulary", json([this](const auto&) {
             return Json{{"classes", Names(*db, sql::kServeVocabularyClasses)},
                         {"scene_categories", Names(*db, sql::kServeVocabularySceneCategories)},
                         {"materials", Names(*db, sql::kServeVocabularyMaterials)},
                         {"visual_textures", Names(*db, sql::kServeVocabularyVisualTextures)},
                         {"tactile_textures", Names(*db, sql::kServeVocabularyTactileTextures)},
                         {"reviews", {"accepted", "rejected", "unreviewed"}}};
           }));
  http.Get(
      R"(/api/plan/(-?\d+))", json([this](const httplib::Request& req) {
        // Floor numbers are ints: a number beyond one names no floor (it was cut to 32
        // bits, and 4294967296 answered floor 0).
        const int64_t number = IdOf(req);
        if (number < std::numeric_limits<int>::min() || number > std::numeric_limits<int>::max()) {
          throw HttpError{404, "no floor " + std::to_string(number)};
        }
        return Plan(static_cast<int>(number));
      }));
  http.Get("/api/objects", json([this](const auto&) { return Rows(*db, sql::kServeObjects); }));
  http.Get(R"(/api/objects/(\d+))",
           json([this](const httplib::Request& req) { return Object(IdOf(req)); }));
  http.Get("/api/rooms", json([this](const auto&) { return Rows(*db, sql::kServeRooms); }));
  http.Get(R"(/api/rooms/(\d+))",
           json([this](const httplib::Request& req) { return Room(IdOf(req)); }));
  http.Get("/api/cameras", json([this](const auto&) { return Rows(*db, sql::kServeCameras); }));
  http.Get(R"(/api/cameras/(\d+))",
           json([this](const httplib::Request& req) { return Camera(IdOf(req)); }));
  http.Get(R"(/api/cameras/(\d+)/instances)", json([this](const httplib::Request& req) {
             return Instances(IdOf(req),
                              req.has_param("stage") ? req.get_param_value("stage") : "project");
           }));
  http.Get(R"(/api/cameras/(\d+)/view)",
           json([this](const httplib::Request& req) { return View(IdOf(req), req); }));
  // How well the pose the page's masks were cast from fits the mesh (sg3d check,
  // docs/CHECK.md): the refined pose where the project stage refined it, else the registered
  // one. Where it does not fit, every mask drawn on the image sits shifted against it.
  http.Get(R"(/api/cameras/(\d+)/check)", json([this](const httplib::Request& req) {
             const db::PanoramaRow camera = CameraRow(IdOf(req));  // 404 for no such camera
             CheckOptions o;
             o.camera = camera.id;
             o.use_refined = camera.refined.has_value();
             const std::vector<CameraCheck> checks = CheckRegistration(*db, o);
             if (checks.empty()) throw HttpError{404, "no such camera"};
             Json j = Json::parse(CheckToJson(checks.front()));
             j["pose"] = o.use_refined ? "refined" : "registered";
             return j;
           }));
  http.Get(R"(/api/objects/(\d+)/crop)",
           json([this](const httplib::Request& req) { return Crop(IdOf(req), req); }));
  http.Get("/api/changes", json([this](const httplib::Request& req) {
             return Rows(*db, sql::kServeChanges,
                         static_cast<int64_t>(Param(req, "limit", 200, 1, 10000)));
           }));
}

// The edit API (--edit): sg3d set, merge, split and undo, through the code of the CLI.
void Server::Impl::EditRoutes() {
  auto json = [this](auto handler) { return RespondJson(true, handler); };
  http.Post("/api/edit", json([this](const httplib::Request& req) { return Edit(BodyOf(req)); }));
  http.Post("/api/merge", json([this](const httplib::Request& req) { return Merge(BodyOf(req)); }));
  http.Post("/api/split",
            json([this](const httplib::Request& req) { return SplitOff(BodyOf(req)); }));
  http.Post("/api/mask",
            json([this](const httplib::Request& req) { return DrawnMask(BodyOf(req)); }));
  http.Post("/api/undo", json([this](const httplib::Request& req) { return Undo(BodyOf(req)); }));
}

void Server::Impl::Routes() {
  FileRoutes();
  ReadRoutes();
  EditRoutes();
  // No compression: on this machine's loopback it costs more than it saves (Debian's httplib
  // answers Accept-Encoding: br at brotli's quality 11: 2.3 s for a 40-room plan of 1.6 MB,
  // which is sent uncompressed in 10 ms). The request is the server's own object.
  http.set_pre_routing_handler([this](const httplib::Request& req, httplib::Response& res) {
    const_cast<httplib::Request&>(req).headers.erase("Accept-Encoding");
    // This httplib bounds a body by its Content-Length only: a chunked body of any size was
    // read whole into memory (256 MiB applied, 1 GiB took 5 GB). No client of the page sends
    // chunked bodies, so any transfer encoding is refused before its body is read, with the
    // documented 413, and the connection closed (its unread body is no next request).
    if (req.has_header("Transfer-Encoding")) {
      res.status = 413;
      res.set_header("Connection", "close");
      res.set_content(Json({{"error",
                             "a body with a Transfer-Encoding is not accepted: send it "
                             "with a Content-Length, at most " +
                                 std::to_string(options.max_body_bytes) + " bytes"}})
                          .dump(),
                      "application/json");
      return httplib::Server::HandlerResponse::Handled;
    }
    return httplib::Server::HandlerResponse::Unhandled;
  });
  http.set_error_handler([](const httplib::Request&, httplib::Response& res) {
    if (res.body.empty()) {
      res.set_content(Json({{"error", "HTTP " + std::to_string(res.status)}}).dump(),
                      "application/json");
    }
  });
}

// The read deadline: httplib times each recv, so a client sending a byte every few seconds
// held a worker for ever, and eight of them froze the server. Every half second this looks at
// the process's connected sockets (each a connection to one client port) and shuts down those
// that have been open for timeout_s without their request reaching a handler (Respond marks
// it): slow clients lose their connection, the others are answered by the free workers.
void Server::Impl::Watch() {
  using Clock = std::chrono::steady_clock;
  // By the socket's inode: fd numbers are reused at once, and on loopback so are client ports
  // (TIME_WAIT reuse), so a new connection keyed by either could inherit an old one's age (and
  // be cut off as it arrived) or its handled mark (and never be).
  std::map<ino_t, Clock::time_point> first_seen;
  const auto deadline = std::chrono::seconds(options.timeout_s);
  while (!stopping) {
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    const Clock::time_point now = Clock::now();
    std::map<ino_t, Clock::time_point> seen;
    std::lock_guard<std::mutex> lock(handling_mutex);
    for (const ConnectedSocket& c : ConnectedSockets()) {
      const auto it = first_seen.find(c.inode);
      const Clock::time_point since = it == first_seen.end() ? now : it->second;
      seen[c.inode] = since;
      if (!handling.count(c.inode) && now - since > deadline) ::shutdown(c.fd, SHUT_RDWR);
    }
    first_seen = std::move(seen);
    for (auto it = handling.begin(); it != handling.end();) {
      it = first_seen.count(*it) ? std::next(it) : handling.erase(it);  // that connection is gone
    }
  }
}

Server::Server(const std::string& db_path, const ServeOptions& options)
    : impl_(std::make_unique<Impl>()) {
  impl_->options = options;
  if (impl_->options.token.empty()) impl_->options.token = RandomToken();
  if (impl_->options.web_dir.empty()) {
    const char* env = std::getenv("SG3D_WEB_DIR");
    const char* home = std::getenv("HOME");
    impl_->options.web_dir =
        env && *env ? env : std::string(home ? home : ".") + "/.cache/sg3d/web";
  }
  if (!std::ifstream(db_path)) Fail(db_path, ": no such database (make one with sg3d build)");
  impl_->db = db::Database::Open(
      db_path, options.edit ? db::Database::Mode::kExisting : db::Database::Mode::kReadOnly);
  impl_->query = std::make_unique<query::SceneQuery>(*impl_->db);
  impl_->http.set_payload_max_length(options.max_body_bytes);
  impl_->http.set_read_timeout(options.timeout_s, 0);
  impl_->http.set_write_timeout(options.timeout_s, 0);
  // One request per connection, so that the read deadline (Watch) counts from its accept; and
  // workers enough that slow clients, until the deadline cuts them off, leave others free.
  impl_->http.set_keep_alive_max_count(1);
  impl_->http.new_task_queue = [] { return new httplib::ThreadPool(kWorkers); };
  impl_->Routes();
  impl_->port = options.port == 0
                    ? impl_->http.bind_to_any_port(options.host)
                    : (impl_->http.bind_to_port(options.host, options.port) ? options.port : -1);
  if (impl_->port < 0) {
    Fail("serve: cannot listen on ", options.host, ":", options.port,
         " (in use? give another --port)");
  }
}

Server::~Server() { Stop(); }

int Server::port() const { return impl_->port; }
const std::string& Server::token() const { return impl_->options.token; }

std::string Server::Url() const {
  std::string url = "http://" + impl_->options.host + ":" + std::to_string(impl_->port) + "/";
  if (impl_->options.edit) url += "?token=" + impl_->options.token;
  return url;
}

void Server::Listen() {
  impl_->stopping = false;
  impl_->watchdog = std::thread([this] { impl_->Watch(); });
  impl_->http.listen_after_bind();
  impl_->stopping = true;
  impl_->watchdog.join();
}
void Server::Stop() { impl_->http.stop(); }

}  // namespace sg3d
