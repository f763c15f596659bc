#include "query/camera_spec.h"

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "db/pose_columns.h"
#include "db/readers.h"
#include "sql/query_sql.h"
#include "util/error.h"
#include "util/json_fields.h"

namespace sg3d::query {

namespace {

using json_fields::Ctx;
using nlohmann::json;

constexpr double kDeg = M_PI / 180.0;

// Messages read "camera JSON: <field>: ...".
const Ctx kCamera{"camera JSON", ""};

[[noreturn]] void Bad(const std::string& field, const std::string& expected, const json& got) {
  kCamera.Key(field).Fail(expected, got);
}

double Number(const json& j, const char* field, const Ctx& at = kCamera) {
  return json_fields::Number(json_fields::Required(j, at, field), at.Key(field));
}

Eigen::Vector3d Vector3(const json& j, const char* field) {
  const auto v =
      json_fields::Numbers<3>(json_fields::Required(j, kCamera, field), kCamera.Key(field));
  return {v[0], v[1], v[2]};
}

// What a camera must be for a ray cast to mean anything (util/limits.h): a stored camera and
// one given as JSON alike.
void CheckCamera(const CameraSpec& c) {
  const Eigen::Vector3d& p = c.world_from_camera.position;
  if (!p.allFinite() || p.cwiseAbs().maxCoeff() > limits::kMaxCoordinate) {
    Fail("camera: position (", p.x(), ", ", p.y(), ", ", p.z(),
         ") is outside the coordinate limit of ±1e6 m");
  }
  if (!c.world_from_camera.rotation.coeffs().allFinite()) Fail("camera: rotation is not finite");
  if (c.panorama) return;
  if (!limits::FocalWithin(c.fx) || !limits::FocalWithin(c.fy)) {
    Fail("camera: focal lengths ", c.fx, ", ", c.fy, " px are outside [1e-3, 1e7]");
  }
  if (!limits::PrincipalPointWithin(c.cx, c.cy, c.width, c.height)) {
    Fail("camera: principal point (", c.cx, ", ", c.cy, ") is more than 1e6 px from the image");
  }
}

void CheckSize(int w, int h, bool panorama) {
  if (!limits::ImageSizeWithin(w, h)) {
    Fail("camera: ", w, "x", h, " is outside the resolution cap (1..", kMaxSide,
         " pixels a side, at most ", kMaxPixels,
         " pixels: a query's time and memory grow with its pixels; docs/LIMITS.md)");
  }
  if (panorama && w != 2 * h)
    Fail("camera: an equirectangular camera needs width = 2 × height, got ", w, "x", h);
}

// Camera axes in the world from a viewing direction and a roll about it (docs/QUERY.md).
Eigen::Quaterniond FromForward(Eigen::Vector3d f, double roll_deg) {
  f.normalize();
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  if (std::abs(f.dot(up)) > 1 - 1e-9) up = Eigen::Vector3d::UnitX();  // straight up or down
  Eigen::Vector3d right = f.cross(up).normalized();
  Eigen::Vector3d down = f.cross(right);
  const double r = roll_deg * kDeg;
  const Eigen::Vector3d x = std::cos(r) * right + std::sin(r) * down;
  const Eigen::Vector3d y = -std::sin(r) * right + std::cos(r) * down;
  Eigen::Matrix3d m;
  m.col(0) = x;
  m.col(1) = y;
  m.col(2) = f;
  return Eigen::Quaterniond(m).normalized();
}

}  // namespace

std::string CameraSpec::Key() const {
  char buf[768];
  const auto& p = world_from_camera.position;
  const auto& q = world_from_camera.rotation;
  const Distortion& d = distortion;
  std::snprintf(buf, sizeof buf,
                "%s %d %d %.17g %.17g %.17g %.17g | %.17g %.17g %.17g | %.17g %.17g %.17g %.17g"
                " | %.17g %.17g %.17g %.17g %.17g",
                panorama ? "equirectangular" : "pinhole", width, height, fx, fy, cx, cy, p.x(),
                p.y(), p.z(), q.w(), q.x(), q.y(), q.z(), d.k1, d.k2, d.p1, d.p2, d.k3);
  return buf;
}

CameraSpec StoredCamera(db::Database& db, int64_t id) {
  db::Statement s = db.Prepare(sql::kQueryCamera);
  s.BindAll(id);
  if (!s.Step()) Fail("camera ", id, ": no camera with this id in ", db.path());
  CameraSpec c;
  c.camera_id = id;
  c.panorama = s.Text(0) == "equirectangular";
  c.width = static_cast<int>(s.Int(1));
  c.height = static_cast<int>(s.Int(2));
  if (!c.panorama) {
    c.fx = s.Double(3);
    c.fy = s.Double(4);
    c.cx = s.Double(5);
    c.cy = s.Double(6);
    if (db.SchemaVersion() >= 11) {  // the lens (migration 11)
      db::Statement l = db.Prepare(sql::kQueryCameraLens);
      l.BindAll(id);
      if (l.Step()) {
        c.distortion = {l.OptDouble(0).value_or(0), l.OptDouble(1).value_or(0),
                        l.OptDouble(2).value_or(0), l.OptDouble(3).value_or(0),
                        l.OptDouble(4).value_or(0)};
      }
    }
  }
  c.world_from_camera = db::PoseColumns(s, 7);
  if (db.SchemaVersion() >= 5) {  // a refined pose, where the project stage made one
    db::Statement r = db.Prepare(sql::kQueryCameraRefined);
    r.BindAll(id);
    if (r.Step()) c.world_from_camera = db::PoseColumns(r, 0);
  }
  c.world_from_camera.rotation.normalize();
  CheckSize(c.width, c.height, c.panorama);
  CheckCamera(c);
  return c;
}

CameraSpec NamedCamera(db::Database& db, const std::string& id_or_name) {
  return StoredCamera(db, db::FindCamera(db, id_or_name));
}

CameraSpec FrameCamera(const Pose& world_from_pano, const Eigen::Matrix3d& pano_from_frame,
                       const PinholeModel& m) {
  CameraSpec spec;
  spec.world_from_camera.position = world_from_pano.position;
  spec.world_from_camera.rotation =
      Eigen::Quaterniond(world_from_pano.rotation.toRotationMatrix() * pano_from_frame).normalized();
  spec.width = m.width(), spec.height = m.height();
  spec.fx = m.fx(), spec.fy = m.fy(), spec.cx = m.cx(), spec.cy = m.cy();
  spec.distortion = m.distortion();
  return spec;
}

CameraSpec CameraFromJson(const std::string& text) {
  json j;
  try {
    j = json::parse(text, json_fields::DepthLimit("camera JSON"));
  } catch (const json::exception& e) {  // parse errors, and numbers beyond a double (1e400)
    Fail("camera JSON: not valid JSON (", e.what(), ")");
  }
  if (!j.is_object()) Fail("camera JSON: expected an object, got ", j.dump());
  for (const auto& [k, v] : j.items()) {
    static const char* known[] = {"position",   "yaw", "pitch",      "roll",  "look_at", "rotation",
                                  "projection", "fov", "intrinsics", "width", "height"};
    bool ok = false;
    for (const char* n : known) ok = ok || k == n;
    if (!ok) Fail("camera JSON: unknown field '", k, "'");
  }
  CameraSpec c;
  const std::string projection =
      j.contains("projection") ? json_fields::String(j["projection"], kCamera.Key("projection"))
                               : std::string("pinhole");
  if (projection != "pinhole" && projection != "equirectangular") {
    Bad("projection", "\"pinhole\" or \"equirectangular\"", j["projection"]);
  }
  c.panorama = projection == "equirectangular";
  c.world_from_camera.position = Vector3(j, "position");
  const int orientations = j.contains("rotation") + j.contains("look_at") + j.contains("yaw");
  if (orientations > 1) Fail("camera JSON: give one of rotation, look_at or yaw/pitch/roll");
  const double roll = j.contains("roll") ? Number(j, "roll") : 0.0;
  if (j.contains("rotation")) {
    const json& r = j["rotation"];
    if (!r.is_array() || r.size() != 4) Bad("rotation", "[w, x, y, z]", r);
    double q[4];
    for (int k = 0; k < 4; ++k) {
      if (!r[k].is_number()) Bad("rotation", "[w, x, y, z]", r);
      q[k] = r[k].get<double>();
    }
    Eigen::Quaterniond quat(q[0], q[1], q[2], q[3]);
    if (std::abs(quat.norm() - 1.0) > 1e-3) Bad("rotation", "a unit quaternion", r);
    c.world_from_camera.rotation = quat.normalized();
  } else if (j.contains("look_at")) {
    const Eigen::Vector3d f = Vector3(j, "look_at") - c.world_from_camera.position;
    if (f.norm() < 1e-9) Fail("camera JSON: look_at equals position");
    c.world_from_camera.rotation = FromForward(f, roll);
  } else {
    const double yaw = j.contains("yaw") ? Number(j, "yaw") : 0.0;
    const double pitch = j.contains("pitch") ? Number(j, "pitch") : 0.0;
    if (std::abs(pitch) > 90) Bad("pitch", "degrees in [-90, 90]", j["pitch"]);
    const Eigen::Vector3d f(std::cos(pitch * kDeg) * std::cos(yaw * kDeg),
                            std::cos(pitch * kDeg) * std::sin(yaw * kDeg), std::sin(pitch * kDeg));
    c.world_from_camera.rotation = FromForward(f, roll);
  }
  auto integer = [&](const char* field, int fallback) {
    if (!j.contains(field)) return fallback;
    if (!j[field].is_number_integer()) Bad(field, "a positive integer", j[field]);
    const int64_t v = j[field].get<int64_t>();
    if (v <= 0 || v > kMaxSide) {
      Fail("camera JSON: ", field, ": ", v, " is outside the resolution cap (1..", kMaxSide, ")");
    }
    return static_cast<int>(v);
  };
  c.width = integer("width", c.panorama ? 2048 : 800);
  c.height = integer("height", c.panorama ? c.width / 2 : c.width);
  CheckSize(c.width, c.height, c.panorama);
  if (!c.panorama) {
    if (j.contains("intrinsics")) {
      const json& k = j["intrinsics"];
      if (!k.is_object()) Bad("intrinsics", "an object {fx, fy, cx, cy}", k);
      const Ctx at = kCamera.Key("intrinsics");
      c.fx = Number(k, "fx", at);
      c.fy = Number(k, "fy", at);
      c.cx = Number(k, "cx", at);
      c.cy = Number(k, "cy", at);
      if (!(c.fx > 0 && c.fy > 0)) Bad("intrinsics", "fx, fy > 0", k);
      Distortion& d = c.distortion;
      for (auto [key, value] :
           {std::pair{"k1", &d.k1}, {"k2", &d.k2}, {"p1", &d.p1}, {"p2", &d.p2}, {"k3", &d.k3}}) {
        if (k.contains(key)) *value = Number(k, key, at);
      }
      for (double v : {d.k1, d.k2, d.p1, d.p2, d.k3}) {
        if (!(std::abs(v) <= 100)) Bad("intrinsics", "distortion coefficients within ±100", k);
      }
    } else {
      const double fov = j.contains("fov") ? Number(j, "fov") : 90.0;
      if (!(fov > 0 && fov < 180)) Bad("fov", "degrees in (0, 180)", j["fov"]);
      c.fx = c.fy = 0.5 * c.width / std::tan(0.5 * fov * kDeg);
      c.cx = 0.5 * c.width;
      c.cy = 0.5 * c.height;
    }
  } else if (j.contains("fov") || j.contains("intrinsics")) {
    Fail("camera JSON: an equirectangular camera sees everything: fov and intrinsics do not apply");
  }
  CheckCamera(c);
  return c;
}

}  // namespace sg3d::query
