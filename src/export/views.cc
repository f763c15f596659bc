#include "export/views.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "framing/image_io.h"
#include "util/error.h"
#include "util/json_fields.h"
#include "util/random.h"

namespace sg3d {

namespace fs = std::filesystem;

namespace {

std::pair<double, double> Range(const std::string& v, const std::string& spec) {
  const size_t dash = v.find('-', 1);
  try {
    if (dash == std::string::npos) {
      const double x = std::stod(v);
      return {x, x};
    }
    return {std::stod(v.substr(0, dash)), std::stod(v.substr(dash + 1))};
  } catch (const std::exception&) {
    Fail("--views: '", spec, "': '", v, "' is not a number or a range A-B");
  }
}

}  // namespace

ViewSpecs ParseViews(const std::vector<std::string>& specs) {
  ViewSpecs out;
  for (const std::string& spec : specs) {
    if (spec == "panoramas") {
      out.panoramas = true;
      continue;
    }
    if (spec == "images") {
      out.images = true;
      continue;
    }
    if (spec.rfind("frames:", 0) == 0) {
      out.frame_sets.emplace_back(spec.substr(7), MakeFrameSet(spec.substr(7)));
      continue;
    }
    if (spec == "crops" || spec.rfind("crops:", 0) == 0) {
      // crops[:SIZE][,every] (or crops:every): the size and the flag in either order.
      out.crops = 480;
      std::stringstream parts(spec.size() > 6 ? spec.substr(6) : "");
      std::string part;
      while (std::getline(parts, part, ',')) {
        if (part == "every") {
          out.crops_every = true;
          continue;
        }
        try {
          size_t used = 0;
          out.crops = std::stoi(part, &used);
          if (used != part.size()) throw std::invalid_argument("trailing");
        } catch (const std::exception&) {
          Fail("--views: '", spec, "': expected crops[:SIZE][,every] (SIZE in pixels)");
        }
      }
      if (out.crops < 32 || out.crops > 4096) {
        Fail("--views: '", spec, "': the size must lie in [32, 4096]");
      }
      continue;
    }
    if (spec.rfind("cameras:", 0) == 0) {
      out.cameras_file = spec.substr(8);
      std::ifstream in(out.cameras_file);
      if (!in) Fail("--views: ", out.cameras_file, ": cannot open the camera list");
      nlohmann::json list;
      try {
        list = nlohmann::json::parse(in, json_fields::DepthLimit(out.cameras_file));
      } catch (const nlohmann::json::exception& e) {
        Fail(out.cameras_file, ": not valid JSON: ", e.what());
      }
      if (!list.is_array()) Fail(out.cameras_file, ": expected a JSON list of cameras");
      for (size_t i = 0; i < list.size(); ++i) {
        // A stored panorama by name ("pano_002") or id (3 or "3"): resolved in each building.
        if (list[i].is_string() || list[i].is_number_integer()) {
          out.camera_names.push_back(list[i].is_string() ? list[i].get<std::string>()
                                                         : std::to_string(list[i].get<int64_t>()));
          if (out.camera_names.back().empty()) Fail(out.cameras_file, ": [", i, "]: empty name");
          out.cameras.emplace_back();
          continue;
        }
        out.camera_names.emplace_back();
        try {
          out.cameras.push_back(query::CameraFromJson(list[i].dump()));
        } catch (const Error& e) {
          Fail(out.cameras_file, ": [", i, "]: ", e.what());
        }
      }
      continue;
    }
    if (spec.rfind("sample:", 0) != 0) {
      Fail("--views: unknown view spec '", spec,
           "' (expected panoramas, images, frames:SET, "
           "sample:N[,fov=A-B][,pitch=A-B][,size=S][,seed=K], "
           "cameras:FILE or crops[:SIZE][,every])");
    }
    std::stringstream parts(spec.substr(7));
    std::string part;
    ViewSample s;
    bool first = true;
    while (std::getline(parts, part, ',')) {
      if (first) {
        first = false;
        try {
          s.n = std::stoi(part);
        } catch (const std::exception&) {
          s.n = -1;
        }
        if (s.n < 1 || s.n > 1000) {
          Fail("--views: '", spec, "': N must be a count from 1 to 1000");
        }
        continue;
      }
      const size_t eq = part.find('=');
      const std::string key = part.substr(0, eq),
                        value = eq == std::string::npos ? "" : part.substr(eq + 1);
      if (key == "fov") {
        std::tie(s.fov_lo, s.fov_hi) = Range(value, spec);
      } else if (key == "pitch") {
        std::tie(s.pitch_lo, s.pitch_hi) = Range(value, spec);
      } else if (key == "size") {
        const size_t x = value.find('x');
        s.size = static_cast<int>(Range(value.substr(0, x), spec).first);
        s.height = x == std::string::npos
                       ? s.size
                       : static_cast<int>(Range(value.substr(x + 1), spec).first);
      } else if (key == "seed") {
        s.seed = static_cast<uint64_t>(Range(value, spec).first);
      } else {
        Fail("--views: '", spec, "': unknown key '", key, "' (fov, pitch, size, seed)");
      }
    }
    if (!(s.fov_lo >= 10 && s.fov_hi <= 150 && s.fov_lo <= s.fov_hi)) {
      Fail("--views: '", spec, "': fov must lie in [10, 150] degrees, low to high");
    }
    if (!(s.pitch_lo >= -80 && s.pitch_hi <= 80 && s.pitch_lo <= s.pitch_hi)) {
      Fail("--views: '", spec, "': pitch must lie in [-80, 80] degrees, low to high");
    }
    if (s.size < 16 || s.size > 4096 || s.height < 16 || s.height > 4096) {
      Fail("--views: '", spec, "': size must be S or WxH, 16 to 4096 px");
    }
    out.samples.push_back(s);
  }
  return out;
}

namespace {

void WriteImageWhole(const Image8& image, const fs::path& path, int quality) {
  const fs::path tmp = path.string() + ".part.jpg";
  try {
    WriteColorImage(image, tmp.string(), quality);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  fs::rename(tmp, path);
}

// "s<k>", "c<k>": a view's name within its panorama (appending avoids a GCC 12 false
// -Wrestrict on "s" + std::string).
std::string ViewName(size_t k, const char* prefix = "s") {
  std::string name = prefix;
  name += std::to_string(k);
  return name;
}

// Unit ray through pixel (x, y) (continuous) of any camera, in its frame.
Eigen::Vector3d CameraRay(const query::CameraSpec& c, double x, double y) {
  return c.panorama ? c.Panorama().PixelToRay(x, y) : c.Pinhole().PixelToRay(x, y);
}

// Any camera at a panorama's centre: each pixel bilinearly from the panorama along its ray.
void ResampleFromPanorama(const Image8& pano, const Pose& pano_pose, const query::CameraSpec& c,
                          Image8* out) {
  out->Resize(c.width, c.height, 3);
  const EquirectangularModel model(pano.width, pano.height);
  const Eigen::Matrix3d r = pano_pose.rotation.toRotationMatrix().transpose() *
                            c.world_from_camera.rotation.toRotationMatrix();
  tbb::parallel_for(0, c.height, [&](int y) {
    for (int x = 0; x < c.width; ++x) {
      const Eigen::Vector2d p = model.RayToPixel(r * CameraRay(c, x + 0.5, y + 0.5));
      const double fx = p.x() - 0.5, fy = std::clamp(p.y() - 0.5, 0.0, pano.height - 1.0);
      const int x0 = static_cast<int>(std::floor(fx)), y0 = static_cast<int>(std::floor(fy));
      const double ax = fx - x0, ay = fy - y0;
      // The seam wraps; the poles clamp.
      const int u0 = ((x0 % pano.width) + pano.width) % pano.width;
      const int u1 = u0 + 1 == pano.width ? 0 : u0 + 1;
      const int v1 = std::min(y0 + 1, pano.height - 1);
      const uint8_t *a = &pano.at(u0, y0), *b = &pano.at(u1, y0);
      const uint8_t *d = &pano.at(u0, v1), *e = &pano.at(u1, v1);
      uint8_t* o = &out->at(x, y);
      for (int ch = 0; ch < 3; ++ch) {
        const double value =
            (1 - ay) * ((1 - ax) * a[ch] + ax * b[ch]) + ay * ((1 - ax) * d[ch] + ax * e[ch]);
        o[ch] = static_cast<uint8_t>(value + 0.5);
      }
    }
  });
}

// The mesh's own colours seen by a camera (first hits; grey by the facing angle where the mesh
// has none; black where no surface is).
void RenderMesh(const Mesh& mesh, const RaycastScene& scene, const query::CameraSpec& c,
                Image8* out) {
  out->Resize(c.width, c.height, 3);
  std::vector<RayHit> hits(static_cast<size_t>(c.width) * c.height);
  if (c.panorama) {
    scene.FirstHitsImage(c.world_from_camera, c.Panorama(), hits.data());
  } else {
    scene.FirstHitsImage(c.world_from_camera, c.Pinhole(), hits.data());
  }
  const bool colours = !mesh.vertex_colors.empty();
  for (int y = 0; y < c.height; ++y) {
    for (int x = 0; x < c.width; ++x) {
      const RayHit& h = hits[static_cast<size_t>(y) * c.width + x];
      for (int ch = 0; ch < 3; ++ch) out->at(x, y, ch) = 0;
      if (h.face == kInvalidFace) continue;
      if (colours) {
        const uint32_t* v = &mesh.faces[3 * h.face];
        for (int ch = 0; ch < 3; ++ch) {
          // Stored r, g, b; images are b, g, r.
          const double value = (1 - h.u - h.v) * mesh.vertex_colors[3 * v[0] + 2 - ch] +
                               h.u * mesh.vertex_colors[3 * v[1] + 2 - ch] +
                               h.v * mesh.vertex_colors[3 * v[2] + 2 - ch];
          out->at(x, y, ch) = static_cast<uint8_t>(std::clamp(std::lround(value), 0L, 255L));
        }
      } else {
        const Eigen::Vector3d d = c.world_from_camera.rotation * CameraRay(c, x + 0.5, y + 0.5);
        const double shade = 60 + 160 * std::abs(mesh.FaceNormal(h.face).dot(d));
        for (int ch = 0; ch < 3; ++ch) out->at(x, y, ch) = static_cast<uint8_t>(shade);
      }
    }
  }
}

}  // namespace

std::string FileSafe(const std::string& s) {
  std::string out;
  for (char c : s) out += std::isalnum(static_cast<unsigned char>(c)) || c == '-' ? c : '_';
  return out;
}

bool JpegComplete(const fs::path& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in || in.tellg() < 4) return false;
  in.seekg(-2, std::ios::end);
  char tail[2];
  in.read(tail, 2);
  return in && static_cast<unsigned char>(tail[0]) == 0xFF &&
         static_cast<unsigned char>(tail[1]) == 0xD9;
}

ExportJson PoseJson(const Pose& p) {
  const Eigen::Quaterniond& q = p.rotation;
  return {{"position", {p.position.x(), p.position.y(), p.position.z()}},
          {"rotation", {q.w(), q.x(), q.y(), q.z()}}};
}

size_t ViewSpecs::PerPanorama() const {
  size_t n = panoramas ? 1 : 0;
  for (const ViewSample& s : samples) n += s.n;
  for (const auto& [name, frames] : frame_sets) n += frames.size();
  return n;
}

bool CameraOwners::any_rendered() const {
  return std::find(rendered.begin(), rendered.end(), true) != rendered.end();
}

CameraOwners AssignCameras(db::Database& db, const ViewSpecs& specs,
                           const std::vector<db::PanoramaRow>& panoramas, bool render) {
  CameraOwners owners;
  owners.panorama.assign(specs.cameras.size(), -1);
  owners.rendered.assign(specs.cameras.size(), false);
  for (size_t i = 0; i < specs.cameras.size(); ++i) {
    if (!specs.camera_names[i].empty()) {
      int64_t id = 0;
      try {
        id = db::FindCamera(db, specs.camera_names[i]);
      } catch (const Error& e) {
        Fail(specs.cameras_file, ": [", i, "]: ", e.what());
      }
      for (size_t k = 0; k < panoramas.size(); ++k) {
        if (panoramas[k].id == id) owners.panorama[i] = static_cast<int>(k);
      }
      if (owners.panorama[i] < 0) {
        Fail(specs.cameras_file, ": [", i, "]: camera '", specs.camera_names[i],
             "' is no panorama");
      }
      continue;
    }
    double best = std::numeric_limits<double>::infinity();
    for (size_t k = 0; k < panoramas.size(); ++k) {
      const Pose& pp = panoramas[k].refined.value_or(panoramas[k].world_from_camera);
      const double d = (pp.position - specs.cameras[i].world_from_camera.position).norm();
      if (d < best) best = d, owners.panorama[i] = static_cast<int>(k);
    }
    owners.rendered[i] = !(best <= 0.05);
    if (owners.rendered[i] && !render) {
      Fail(specs.cameras_file, ": [", i, "]: the camera is ", best,
           " m from the nearest panorama's centre, so it has no real pixels (give --render to "
           "render the mesh's colours)");
    }
  }
  return owners;
}

std::vector<ViewSource> ListViews(const ViewSpecs& specs, const CameraOwners& owners,
                                  const db::PanoramaRow& pano, size_t index, const Pose& pose,
                                  const query::CameraSpec& stored, const std::string& building,
                                  const std::vector<ObjectCrop>& crops) {
  std::vector<ViewSource> list;
  if (specs.panoramas) list.push_back({"pano", stored, {{"kind", "panorama"}}, std::nullopt});
  for (const auto& [set, frames] : specs.frame_sets) {
    for (const FrameSpec& f : frames) {
      list.push_back({FileSafe(set) + "_" + FileSafe(f.Suffix()),
                      query::FrameCamera(pose, f.PanoFromFrame(), f.Model()),
                      {{"kind", "frame"},
                       {"set", set},
                       {"yaw", f.yaw_deg},
                       {"pitch", f.pitch_deg},
                       {"fov", f.fov_deg}},
                      f});
    }
  }
  for (size_t i = 0; i < specs.cameras.size(); ++i) {
    if (owners.panorama[i] != static_cast<int>(index)) continue;
    const bool named = !specs.camera_names[i].empty();
    ViewSource v{ViewName(i, "c"),
                 named ? stored : specs.cameras[i],
                 {{"kind", "camera"}, {"index", i}, {"file", specs.cameras_file}},
                 std::nullopt};
    if (named) v.view["name"] = specs.camera_names[i];
    v.resample = !named && !owners.rendered[i];
    v.render = owners.rendered[i];
    list.push_back(v);
  }
  for (const ViewSample& s : specs.samples) {
    // Per panorama and spec, its own stream: adding panoramas does not move the others'.
    Random r(s.seed ^ std::hash<std::string>{}(building + "/" + pano.name));
    for (int k = 0; k < s.n; ++k) {
      FrameSpec f;
      f.yaw_deg = r.Uniform(-180, 180);
      f.pitch_deg = r.Uniform(s.pitch_lo, s.pitch_hi);
      f.fov_deg = r.Uniform(s.fov_lo, s.fov_hi);
      f.size = s.size;
      ViewSource v{
          ViewName(list.size()),
          query::FrameCamera(pose, f.PanoFromFrame(), f.Model()),
          {{"kind", "sample"}, {"yaw", f.yaw_deg}, {"pitch", f.pitch_deg}, {"fov", f.fov_deg}},
          f};
      if (s.height != s.size) {
        // Not square: the same horizontal field of view over W × H, resampled along each
        // pixel's ray (the frame sampler makes square frames).
        v.spec.height = s.height;
        v.spec.cy = 0.5 * s.height;
        v.frame.reset();
        v.resample = true;
      }
      list.push_back(v);
    }
  }
  for (const ObjectCrop& c : crops) {
    const FrameSpec f = CropFrame(pose, c.box, specs.crops);
    list.push_back({"o" + std::to_string(c.object),
                    query::FrameCamera(pose, f.PanoFromFrame(), f.Model()),
                    {{"kind", "crop"},
                     {"object", c.object},
                     {"yaw", f.yaw_deg},
                     {"pitch", f.pitch_deg},
                     {"fov", f.fov_deg}},
                    f});
  }
  return list;
}

std::vector<ViewSource> ImageCropViews(const PinholeModel& lens, const Pose& pose,
                                       const std::vector<ObjectCrop>& crops) {
  std::vector<ViewSource> list;
  for (const ObjectCrop& c : crops) {
    const std::optional<FrameSpec> f = ImageCropFrame(pose, lens, c.box);
    if (!f) continue;
    list.push_back(
        {"o" + std::to_string(c.object),
         query::FrameCamera(pose, Eigen::Matrix3d::Identity(), f->tile->model),
         {{"kind", "crop"}, {"object", c.object}, {"x0", f->tile->x0}, {"y0", f->tile->y0}},
         *f});
  }
  return list;
}

ViewPixels::ViewPixels(const db::PanoramaRow& pano, const Pose& pose,
                       const std::vector<ViewSource>& views, const Mesh* mesh,
                       const RaycastScene* scene)
    : pose_(pose), mesh_(mesh), scene_(scene) {
  ReadPanoramaImage(pano, &image_);
  // The sampled views' maps, prepared together once per panorama.
  std::vector<FrameSpec> frames;
  for (const ViewSource& v : views) {
    if (v.frame) frames.push_back(*v.frame);
  }
  if (!frames.empty()) {
    sampler_ = std::make_unique<FrameSampler>(image_.width, image_.height);
    sampler_->Prepare(frames);
    sampler_->SetPanorama(image_);
  }
}

void ViewPixels::Write(const ViewSource& v, const fs::path& path, int quality) const {
  if (!v.frame && !v.resample && !v.render) return WriteImageWhole(image_, path, quality);
  Image8 frame;
  if (v.frame) {
    sampler_->SampleColor(*v.frame, &frame);
  } else if (v.render) {
    RenderMesh(*mesh_, *scene_, v.spec, &frame);
  } else {
    ResampleFromPanorama(image_, pose_, v.spec, &frame);
  }
  WriteImageWhole(frame, path, quality);
}

}  // namespace sg3d
