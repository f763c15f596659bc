#include "scan/scan.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <set>

#include "scan/mesh_io.h"
#include "util/error.h"
#include "util/json_fields.h"
#include "util/limits.h"

namespace sg3d {

namespace fs = std::filesystem;
using namespace json_fields;

namespace {

constexpr const char kFormat[] = "sg3d-scan";
constexpr int kFormatVersion = 1;

std::string Resolve(const std::string& dir, const std::string& file, const Ctx& ctx) {
  if (file.empty()) ctx.FailMessage("expected a file name, got an empty string");
  const fs::path p = fs::path(file).is_absolute() ? fs::path(file) : fs::path(dir) / file;
  std::error_code ec;  // a name the system cannot look up (too long) is not found: no throw
  if (!fs::exists(p, ec) || ec) ctx.FailMessage("file '" + p.string() + "' not found");
  return p.string();
}

// A camera's name becomes file names (frames export) and labels: printable, no path
// separators, not "." or "..".
void CheckName(const std::string& name, const Ctx& ctx) {
  const std::string_view problem = limits::NameProblem(name);
  if (!problem.empty()) ctx.FailMessage("the name " + std::string(problem));
}

Pose ReadPose(const Json& j, const Ctx& ctx, const ScanReadOptions& options) {
  Object(j, ctx);
  const auto pos = Numbers<3>(Required(j, ctx, "position"), ctx.Key("position"));
  for (double v : pos) {
    if (std::abs(v) > limits::kMaxCoordinate) {
      ctx.Key("position")
          .FailMessage("coordinate " + std::to_string(v) + " is outside the limit of ±1e6 m");
    }
  }
  const Ctx rctx = ctx.Key("rotation");
  const Json& r = Required(j, ctx, "rotation");
  if (!r.is_array() || r.size() != 4) rctx.Fail("an array of 4 numbers [w, x, y, z]", r);
  const auto q = Numbers<4>(r, rctx);
  const double norm = std::sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
  if (std::abs(norm - 1.0) > options.quaternion_tolerance) {
    rctx.FailMessage("quaternion [w, x, y, z] has norm " + std::to_string(norm) +
                     ", expected a unit quaternion (tolerance " +
                     std::to_string(options.quaternion_tolerance) + ")");
  }
  Pose pose;
  pose.position = {pos[0], pos[1], pos[2]};
  pose.rotation = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized();
  return pose;
}

// Why a pinhole lens cannot be used, or "": its distortion coefficients must be finite and
// small (|k| ≤ 100), and the undistortion must invert the distortion at the image's corners and
// edge midpoints to 1e-3 px (beyond that the lens folds over and a pixel has no one ray).
std::string LensProblem(const PinholeModel& m) {
  const Distortion& d = m.distortion();
  for (double v : {d.k1, d.k2, d.p1, d.p2, d.k3}) {
    if (!std::isfinite(v) || std::abs(v) > 100) {
      return "distortion coefficients (k1 k2 p1 p2 k3) must be finite and within ±100";
    }
  }
  if (!d.Any()) return "";
  for (double fx : {0.0, 0.5, 1.0}) {
    for (double fy : {0.0, 0.5, 1.0}) {
      const double x = fx * m.width(), y = fy * m.height();
      const Eigen::Vector3d ray = m.PixelToRay(x, y);
      Eigen::Vector2d back;
      if (!ray.allFinite() || !m.Project(ray, &back) ||
          (back - Eigen::Vector2d(x, y)).norm() > 1e-3) {
        return "the lens distortion does not invert at pixel (" + std::to_string(int(x)) + ", " +
               std::to_string(int(y)) + "): the model folds over inside the image";
      }
    }
  }
  return "";
}

ScanCamera ReadCamera(const Json& j, const Ctx& ctx, const std::string& dir, bool pinhole,
                      const ScanReadOptions& options) {
  Object(j, ctx);
  ScanCamera cam;
  cam.name = String(Required(j, ctx, "name"), ctx.Key("name"));
  CheckName(cam.name, ctx.Key("name"));
  cam.file = String(Required(j, ctx, "file"), ctx.Key("file"));
  cam.path = Resolve(dir, cam.file, ctx.Key("file"));
  cam.width = PositiveInt(Required(j, ctx, "width"), ctx.Key("width"));
  cam.height = PositiveInt(Required(j, ctx, "height"), ctx.Key("height"));
  if (!limits::ImageSizeWithin(cam.width, cam.height)) {
    ctx.FailMessage(std::to_string(cam.width) + "x" + std::to_string(cam.height) +
                    " is over the image limit (" + std::to_string(limits::kMaxImageSide) +
                    " a side, " + std::to_string(limits::kMaxImagePixels) + " pixels)");
  }
  if (!pinhole && cam.width != 2 * cam.height) {
    ctx.FailMessage("panorama is " + std::to_string(cam.width) + "x" + std::to_string(cam.height) +
                    ", expected an equirectangular image with width = 2 x height");
  }
  if (pinhole) {
    const Ctx ictx = ctx.Key("intrinsics");
    const Json& in = Object(Required(j, ctx, "intrinsics"), ictx);
    PinholeIntrinsics k;
    k.fx = Number(Required(in, ictx, "fx"), ictx.Key("fx"));
    k.fy = Number(Required(in, ictx, "fy"), ictx.Key("fy"));
    k.cx = Number(Required(in, ictx, "cx"), ictx.Key("cx"));
    k.cy = Number(Required(in, ictx, "cy"), ictx.Key("cy"));
    if (!limits::FocalWithin(k.fx) || !limits::FocalWithin(k.fy)) {
      ictx.FailMessage("focal lengths must be in [1e-3, 1e7] px");
    }
    if (!limits::PrincipalPointWithin(k.cx, k.cy, cam.width, cam.height)) {
      ictx.FailMessage("the principal point is more than 1e6 px from the image");
    }
    for (auto [key, value] : {std::pair{"k1", &k.distortion.k1},
                              {"k2", &k.distortion.k2},
                              {"p1", &k.distortion.p1},
                              {"p2", &k.distortion.p2},
                              {"k3", &k.distortion.k3}}) {
      if (in.contains(key)) *value = Number(in.at(key), ictx.Key(key));
    }
    const std::string lens = LensProblem(k.Model(cam.width, cam.height));
    if (!lens.empty()) ictx.FailMessage(lens);
    cam.intrinsics = k;
    // Its depth image: the "depth" field, else the <stem>.depth.png beside the image.
    if (Has(j, "depth")) {
      cam.depth_path = Resolve(dir, String(j["depth"], ctx.Key("depth")), ctx.Key("depth"));
    } else {
      std::error_code ec;  // a name too long to look up is no depth image
      if (fs::is_regular_file(DepthPathOf(cam.path), ec)) cam.depth_path = DepthPathOf(cam.path);
    }
  } else if (Has(j, "depth")) {
    ctx.Key("depth").FailMessage("a panorama has no depth image here (posed images only)");
  }
  cam.world_from_camera =
      ReadPose(Required(j, ctx, "world_from_camera"), ctx.Key("world_from_camera"), options);
  return cam;
}

Json PoseJson(const Pose& p) {
  const auto& q = p.rotation;
  return {{"position", {p.position.x(), p.position.y(), p.position.z()}},
          {"rotation", {q.w(), q.x(), q.y(), q.z()}}};
}

Json CameraJson(const ScanCamera& c) {
  Json j = {{"name", c.name}, {"file", c.file}, {"width", c.width}, {"height", c.height}};
  if (c.intrinsics) {
    j["intrinsics"] = {{"fx", c.intrinsics->fx},
                       {"fy", c.intrinsics->fy},
                       {"cx", c.intrinsics->cx},
                       {"cy", c.intrinsics->cy}};
    const Distortion& d = c.intrinsics->distortion;
    if (d.Any()) {
      for (auto [key, value] :
           {std::pair{"k1", d.k1}, {"k2", d.k2}, {"p1", d.p1}, {"p2", d.p2}, {"k3", d.k3}}) {
        j["intrinsics"][key] = value;
      }
    }
  }
  j["world_from_camera"] = PoseJson(c.world_from_camera);
  return j;
}

std::string Relative(const std::string& path, const std::string& dir) {
  return fs::relative(path, dir).string();
}

}  // namespace

void CheckCamera(const ScanCamera& cam, const std::string& where) {
  const std::string_view problem = limits::NameProblem(cam.name);
  if (!problem.empty()) Fail(where, ": camera name '", cam.name, "': the name ", problem);
  if (!limits::ImageSizeWithin(cam.width, cam.height)) {
    Fail(where, ": image '", cam.path, "' is ", cam.width, "x", cam.height,
         ", over the image limit (", limits::kMaxImageSide, " a side, ", limits::kMaxImagePixels,
         " pixels)");
  }
  if (!cam.intrinsics && cam.width != 2 * cam.height) {
    Fail(where, ": panorama '", cam.path, "' is ", cam.width, "x", cam.height,
         ", expected an equirectangular image with width = 2 x height");
  }
  if (cam.intrinsics) {
    const PinholeIntrinsics& k = *cam.intrinsics;
    if (!limits::FocalWithin(k.fx) || !limits::FocalWithin(k.fy)) {
      Fail(where, ": camera '", cam.name, "': focal lengths must be in [1e-3, 1e7] px");
    }
    if (!limits::PrincipalPointWithin(k.cx, k.cy, cam.width, cam.height)) {
      Fail(where, ": camera '", cam.name, "': the principal point is more than 1e6 px away");
    }
    const std::string lens = LensProblem(k.Model(cam.width, cam.height));
    if (!lens.empty()) Fail(where, ": camera '", cam.name, "': ", lens);
  }
  const Eigen::Vector3d& p = cam.world_from_camera.position;
  if (!p.allFinite() || p.cwiseAbs().maxCoeff() > limits::kMaxCoordinate) {
    Fail(where, ": camera '", cam.name, "': position is not finite or outside the limit of ±1e6 m");
  }
}

Mesh ReadScanMesh(const Scan& scan) {
  Mesh mesh = ReadMesh(scan.mesh_path);
  const Eigen::Matrix3d& r = scan.world_from_mesh;
  if (r.isIdentity(0)) return mesh;
  // A signed permutation: row i takes coordinate axis[i] times sign[i], exactly.
  int axis[3];
  float sign[3];
  for (int i = 0; i < 3; ++i) {
    axis[i] = -1;
    for (int j = 0; j < 3; ++j) {
      if (r(i, j) == 1 || r(i, j) == -1) {
        SG3D_CHECK(axis[i] < 0, "world_from_mesh is not a signed permutation");
        axis[i] = j;
        sign[i] = static_cast<float>(r(i, j));
      } else {
        SG3D_CHECK(r(i, j) == 0, "world_from_mesh is not a signed permutation");
      }
    }
    SG3D_CHECK(axis[i] >= 0, "world_from_mesh is not a signed permutation");
  }
  for (size_t v = 0; v < mesh.NumVertices(); ++v) {
    const float in[3] = {mesh.vertices[3 * v], mesh.vertices[3 * v + 1], mesh.vertices[3 * v + 2]};
    for (int i = 0; i < 3; ++i) mesh.vertices[3 * v + i] = sign[i] * in[axis[i]];
  }
  return mesh;
}

Scan ReadScan(const std::string& dir, const ScanReadOptions& options) {
  Scan scan;
  scan.dir = dir;
  scan.json_path = (fs::path(dir) / "scan.json").string();
  if (!fs::is_directory(dir)) Fail(dir, ": not a scan folder (no such directory)");
  std::ifstream in(scan.json_path);
  if (!in) Fail(scan.json_path, ": cannot open (a scan folder holds scan.json)");
  Json root;
  try {
    root = Json::parse(in, json_fields::DepthLimit(scan.json_path));
  } catch (const Json::exception& e) {  // parse errors, and numbers beyond a double (1e400)
    Fail(scan.json_path, ": not valid JSON: ", e.what());
  }
  const Ctx ctx{scan.json_path, ""};
  if (!root.is_object()) Fail(scan.json_path, ": expected a JSON object at the top level");
  if (Has(root, "format")) {
    const std::string f = String(root["format"], ctx.Key("format"));
    if (f != kFormat) ctx.Key("format").FailMessage("expected \"sg3d-scan\", got \"" + f + "\"");
  }
  if (Has(root, "version")) {
    const int v = PositiveInt(root["version"], ctx.Key("version"));
    if (v > kFormatVersion) {
      ctx.Key("version").FailMessage("scan format version " + std::to_string(v) +
                                     " is newer than this sg3d reads (" +
                                     std::to_string(kFormatVersion) + ")");
    }
  }
  scan.name =
      Has(root, "name") ? String(root["name"], ctx.Key("name")) : fs::path(dir).filename().string();
  scan.mesh_file = String(Required(root, ctx, "mesh"), ctx.Key("mesh"));
  scan.mesh_path = Resolve(dir, scan.mesh_file, ctx.Key("mesh"));

  std::set<std::string> names;
  auto read_list = [&](const char* key, bool pinhole, std::vector<ScanCamera>* out) {
    if (!Has(root, key)) return;
    const Ctx lctx = ctx.Key(key);
    const Json& list = Array(root[key], lctx);
    for (size_t i = 0; i < list.size(); ++i) {
      ScanCamera cam = ReadCamera(list[i], lctx.Index(i), dir, pinhole, options);
      if (!names.insert(cam.name).second) {
        lctx.Index(i).Key("name").FailMessage("duplicate camera name '" + cam.name + "'");
      }
      out->push_back(std::move(cam));
    }
  };
  if (!Has(root, "panoramas")) ctx.Key("panoramas").FailMessage("required field is missing");
  read_list("panoramas", false, &scan.panoramas);
  read_list("images", true, &scan.images);

  if (Has(root, "ground_truth")) {
    const Ctx gctx = ctx.Key("ground_truth");
    const Json& gt = Object(root["ground_truth"], gctx);
    if (Has(gt, "database")) {
      scan.ground_truth_db =
          Resolve(dir, String(gt["database"], gctx.Key("database")), gctx.Key("database"));
    }
    if (Has(gt, "distractors")) {
      scan.ground_truth_distractors =
          Resolve(dir, String(gt["distractors"], gctx.Key("distractors")), gctx.Key("distractors"));
    }
  }
  if (Has(root, "rooms")) {
    scan.rooms_file = Resolve(dir, String(root["rooms"], ctx.Key("rooms")), ctx.Key("rooms"));
  }
  return scan;
}

void WriteScan(const Scan& scan) {
  Json root = {{"format", kFormat},
               {"version", kFormatVersion},
               {"name", scan.name},
               {"mesh", scan.mesh_file}};
  root["panoramas"] = Json::array();
  for (const auto& c : scan.panoramas) root["panoramas"].push_back(CameraJson(c));
  if (!scan.images.empty()) {
    root["images"] = Json::array();
    for (const auto& c : scan.images) {
      Json j = CameraJson(c);
      if (!c.depth_path.empty()) j["depth"] = Relative(c.depth_path, scan.dir);
      root["images"].push_back(std::move(j));
    }
  }
  if (scan.ground_truth_db || scan.ground_truth_distractors) {
    Json gt = Json::object();
    if (scan.ground_truth_db) gt["database"] = Relative(*scan.ground_truth_db, scan.dir);
    if (scan.ground_truth_distractors) {
      gt["distractors"] = Relative(*scan.ground_truth_distractors, scan.dir);
    }
    root["ground_truth"] = gt;
  }
  if (scan.rooms_file) root["rooms"] = Relative(*scan.rooms_file, scan.dir);
  const std::string path = (fs::path(scan.dir) / "scan.json").string();
  std::ofstream out(path);
  if (!out) Fail(path, ": cannot open for writing");
  out << root.dump(2) << "\n";
  if (!out) Fail(path, ": write failed");
}

std::string DepthPathOf(const std::string& path) {
  const std::filesystem::path p(path);
  return (p.parent_path() / (p.stem().string() + ".depth.png")).string();
}

}  // namespace sg3d
