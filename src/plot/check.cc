#include "plot/check.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <optional>

#include "db/mesh_store.h"
#include "db/readers.h"
#include "framing/depth_image.h"
#include "framing/image_io.h"
#include "raycast/raycast_scene.h"
#include "util/error.h"

namespace sg3d {

namespace {

// Mesh edges as seen from a pose: pixels where the depth jumps by more than kDepthJump of the
// nearer depth towards the right or lower neighbour, or where the surface bends by more than
// kCreaseDeg along the row or the column: the chords to the points `s` pixels either side
// turn by that much (wall corners, door frames, furniture outlines). Rays that hit nothing are
// edges against what they border. Creases come from chords of the cast points, not from face
// normals: on a scanned or depth-made mesh, millimetres of range noise on centimetre faces turn
// face normals by tens of degrees everywhere, and the check saw edges on every pixel and
// drifted an exact pose by 5°.
cv::Mat1b MeshEdges(const CameraModel& model, const std::vector<RayHit>& hits) {
  constexpr double kDepthJump = 0.05;
  constexpr double kCreaseDeg = 30.0;
  const int w = model.width(), h = model.height();
  const int s = std::max(2, w / 256);  // pixels: 4 at 1024, 8 at 2048
  const double cos_crease = std::cos(kCreaseDeg * M_PI / 180.0);
  std::vector<Eigen::Vector3d> point(hits.size());
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t i = static_cast<size_t>(y) * w + x;
      if (hits[i].face != kInvalidFace) point[i] = model.PixelToRay(x + 0.5, y + 0.5) * hits[i].t;
    }
  }
  auto jump = [&](size_t a, size_t b) {
    if ((hits[a].face == kInvalidFace) != (hits[b].face == kInvalidFace)) return true;
    if (hits[a].face == kInvalidFace) return false;
    return std::abs(hits[a].t - hits[b].t) > kDepthJump * std::min(hits[a].t, hits[b].t);
  };
  // The chords from a − s to a and from a to a + s turn by more than kCreaseDeg (all hits).
  auto bends = [&](size_t before, size_t at, size_t after) {
    if (hits[before].face == kInvalidFace || hits[after].face == kInvalidFace) return false;
    const Eigen::Vector3d u = point[at] - point[before], v = point[after] - point[at];
    const double n = u.norm() * v.norm();
    return n > 0 && u.dot(v) < cos_crease * n;
  };
  cv::Mat1b edges(h, w, uchar(0));
  // A panorama's columns wrap at its seam; a pinhole image's stop at its edges.
  const bool wraps = !model.is_pinhole();
  auto at = [&](int x, int y) {
    return static_cast<size_t>(y) * w + (wraps ? ((x % w) + w) % w : std::clamp(x, 0, w - 1));
  };
  for (int y = 0; y + 1 < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t i = at(x, y);
      bool edge = jump(i, at(x + 1, y)) || jump(i, at(x, y + 1));
      if (!edge && hits[i].face != kInvalidFace) {
        edge = bends(at(x - s, y), i, at(x + s, y)) ||
               (y >= s && y + s < h && bends(at(x, y - s), i, at(x, y + s)));
      }
      if (edge) edges(y, x) = 255;
    }
  }
  return edges;
}

// Depth residuals of a posed image against the mesh cast from `pose`: 16-bit millimetres along
// the camera's z, 0 where the sensor has none. A depth image of the image's size is the
// image's lens (`hits`, its cast); one of another size needs its own (DepthLensOf), cast anew.
void CompareDepth(const db::PanoramaRow& p, const std::string& depth_path,
                  const RaycastScene& scene, const Pose& pose, const std::vector<RayHit>& hits,
                  CameraCheck* c) {
  c->depth_image = depth_path;
  if (c->depth_image.empty()) return;
  const DepthImage depth = ReadDepthImage(depth_path, *p.pinhole);
  c->depth_note = depth.note;
  if (!depth.lens) return;
  const PinholeModel& lens = *depth.lens;
  std::vector<RayHit> own;
  const std::vector<RayHit>* cast = &hits;
  if (depth.width != p.width || depth.height != p.height) {
    own.resize(static_cast<size_t>(depth.width) * depth.height);
    scene.FirstHitsImage(pose, lens, own.data());
    cast = &own;
  }
  std::vector<float> residual;
  for (int y = 0; y < depth.height; ++y) {
    for (int x = 0; x < depth.width; ++x) {
      const size_t i = static_cast<size_t>(y) * depth.width + x;
      const uint16_t mm = depth.mm[i];
      const RayHit& h = (*cast)[i];
      if (!mm || h.face == kInvalidFace) continue;
      const double z = h.t * lens.PixelToRay(x + 0.5, y + 0.5).z();
      residual.push_back(static_cast<float>(std::abs(mm / 1000.0 - z)));
    }
  }
  c->depth_pixels = residual.size();
  if (residual.empty()) return;
  c->depth_within_5cm =
      static_cast<double>(std::count_if(residual.begin(), residual.end(),
                                        [](float r) { return r <= 0.05f; })) /
      static_cast<double>(residual.size());
  std::nth_element(residual.begin(), residual.begin() + residual.size() / 2, residual.end());
  c->depth_median_m = residual[residual.size() / 2];
}

}  // namespace

std::vector<CameraCheck> CheckRegistration(db::Database& db, const CheckOptions& options) {
  if (!(options.flag_deg > 0)) Fail("check: --flag-deg must be > 0");
  if (!(options.flag_depth_m > 0)) Fail("check: --flag-depth-m must be > 0");
  const Mesh mesh = db::ReadMesh(db);
  const RaycastScene scene(mesh);
  if (!options.overlay_dir.empty()) std::filesystem::create_directories(options.overlay_dir);
  const std::vector<db::PanoramaRow> cameras = db::ReadCameraImages(db);
  const std::vector<std::string> depth_paths = DepthImagePaths(db, cameras);
  std::vector<CameraCheck> out;
  std::vector<RayHit> hits;
  Image8 image;
  for (size_t k = 0; k < cameras.size(); ++k) {
    const db::PanoramaRow& p = cameras[k];
    if (options.camera && *options.camera != p.id) continue;
    if (options.use_refined && !p.refined) {
      Fail(db.path(), ": camera ", p.name, " has no refined pose (run the project stage)");
    }
    const Pose pose = options.use_refined ? *p.refined : p.world_from_camera;
    ReadPanoramaImage(p, &image);
    const cv::Mat3b bgr(image.height, image.width, reinterpret_cast<cv::Vec3b*>(image.data.data()));
    cv::Mat1b grey, image_edges;
    cv::cvtColor(bgr, grey, cv::COLOR_BGR2GRAY);
    cv::GaussianBlur(grey, grey, cv::Size(5, 5), 1.2);
    cv::Canny(grey, image_edges, 40, 100);
    // Distance of every pixel to the nearest image edge (0 on one).
    cv::Mat1f distance;
    cv::distanceTransform(255 - image_edges, distance, cv::DIST_L2, cv::DIST_MASK_PRECISE);

    hits.resize(static_cast<size_t>(p.width) * p.height);
    const CameraModel model = p.Model();
    scene.FirstHitsImage(pose, model, hits.data());
    const cv::Mat1b mesh_edges = MeshEdges(model, hits);
    // Mesh edge points, at latitudes within ±60° on a panorama (the poles stretch an
    // equirectangular image without bound), anywhere in a pinhole image, at most kMaxSamples
    // evenly strided.
    const int band = model.is_pinhole() ? 0 : p.height / 6;
    std::vector<Eigen::Vector3d> points;
    for (int y = band; y < p.height - band; ++y) {
      for (int x = 0; x < p.width; ++x) {
        const RayHit& hit = hits[static_cast<size_t>(y) * p.width + x];
        if (!mesh_edges(y, x) || hit.face == kInvalidFace) continue;
        points.push_back(pose.ToWorld(model.PixelToRay(x + 0.5, y + 0.5) * hit.t));
      }
    }
    constexpr size_t kMaxSamples = 30000;
    if (points.size() > kMaxSamples) {
      const double stride = static_cast<double>(points.size()) / kMaxSamples;
      for (size_t k = 0; k < kMaxSamples; ++k) points[k] = points[static_cast<size_t>(k * stride)];
      points.resize(kMaxSamples);
    }
    // Chamfer distance of a rotation (axis-angle in the camera frame): the mean distance from
    // the projected points to the nearest image edge, each capped at kCap pixels (an edge the
    // image lacks, or a texture edge, must not dominate), bilinear in the distance map.
    constexpr float kCap = 8.0f;
    auto chamfer = [&](const Eigen::Vector3d& r) {
      Pose q = pose;
      if (r.norm() > 0) q.rotation = pose.rotation * Eigen::AngleAxisd(r.norm(), r.normalized());
      double sum = 0;
      for (const Eigen::Vector3d& x : points) {
        Eigen::Vector2d px;
        float d = kCap;  // out of a pinhole image: as far as an edge can count
        if (!model.RayToPixel(q.ToCamera(x), &px)) {
          sum += d;
          continue;
        }
        const float u = static_cast<float>(px.x() - 0.5), v = static_cast<float>(px.y() - 0.5);
        if (v >= 0 && v < p.height - 1 && (!model.is_pinhole() || (u >= 0 && u < p.width - 1))) {
          const int x0 = static_cast<int>(std::floor(u)), y0 = static_cast<int>(v);
          const float fx = u - std::floor(u), fy = v - y0;
          auto at = [&](int xx, int yy) {
            return distance(yy, (xx % p.width + p.width) % p.width);
          };
          d = (1 - fy) * ((1 - fx) * at(x0, y0) + fx * at(x0 + 1, y0)) +
              fy * ((1 - fx) * at(x0, y0 + 1) + fx * at(x0 + 1, y0 + 1));
        }
        sum += std::min(d, kCap);
      }
      return points.empty() ? 0.0 : sum / points.size();
    };
    // Pattern search over the three rotation parameters: ± step, best improvement, halving
    // from 0.5° to 0.01°, within 5°.
    Eigen::Vector3d r = Eigen::Vector3d::Zero();
    double best = chamfer(r);
    const double before = best;
    for (double step = 0.5 * M_PI / 180; step >= 0.01 * M_PI / 180;) {
      Eigen::Vector3d best_r = r;
      for (int k = 0; k < 3; ++k) {
        for (double sign : {-1.0, 1.0}) {
          Eigen::Vector3d t = r;
          t[k] += sign * step;
          if (t.norm() > 5 * M_PI / 180) continue;
          const double c = chamfer(t);
          if (c < best) {
            best = c;
            best_r = t;
          }
        }
      }
      if (best_r == r) {
        step /= 2;
      } else {
        r = best_r;
      }
    }
    CameraCheck c;
    c.camera_id = p.id;
    c.name = p.name;
    c.edge_samples = points.size();
    c.chamfer_px = before;
    c.chamfer_aligned_px = best;
    c.misalignment_deg = r.norm() * 180 / M_PI;
    // In pixels at the image's centre: a panorama's 360° span its width; a pinhole's focal
    // length turns a radian into fx pixels.
    c.misalignment_px =
        p.pinhole ? r.norm() * p.pinhole->fx() : c.misalignment_deg * p.width / 360.0;
    if (p.pinhole) CompareDepth(p, depth_paths[k], scene, pose, hits, &c);
    c.flagged = points.empty() || c.misalignment_deg > options.flag_deg ||
                (c.depth_pixels > 0 && c.depth_median_m > options.flag_depth_m);
    if (!options.overlay_dir.empty()) {
      // The image dimmed, its edges green, the mesh's edges red: offsets show as parallel pairs.
      cv::Mat3b overlay = bgr * 0.5;
      overlay.setTo(cv::Vec3b(0, 200, 0), image_edges);
      overlay.setTo(cv::Vec3b(0, 0, 255), mesh_edges);
      char caption[160];
      std::snprintf(caption, sizeof caption, "%s: misaligned %.3f deg = %.1f px (%s)",
                    p.name.c_str(), c.misalignment_deg, c.misalignment_px,
                    c.flagged ? "FLAGGED" : "ok");
      cv::putText(overlay, caption, {10, 28}, cv::FONT_HERSHEY_SIMPLEX, 0.8,
                  cv::Scalar(255, 255, 255), 2, cv::LINE_AA);
      c.overlay = (std::filesystem::path(options.overlay_dir) / (p.name + "-check.png")).string();
      if (!cv::imwrite(c.overlay, overlay)) Fail(c.overlay, ": cannot write the overlay");
    }
    out.push_back(std::move(c));
  }
  if (options.camera && out.empty()) {
    Fail(db.path(), ": camera ", *options.camera, " is not a camera of this database");
  }
  return out;
}

std::string CheckToJson(const CameraCheck& c) {
  return nlohmann::ordered_json{{"camera_id", c.camera_id},
                                {"name", c.name},
                                {"edge_samples", c.edge_samples},
                                {"misalignment_deg", c.misalignment_deg},
                                {"misalignment_px", c.misalignment_px},
                                {"chamfer_px", c.chamfer_px},
                                {"chamfer_aligned_px", c.chamfer_aligned_px},
                                {"depth_image", c.depth_image},
                                {"depth_note", c.depth_note},
                                {"depth_pixels", c.depth_pixels},
                                {"depth_median_m", c.depth_median_m},
                                {"depth_within_5cm", c.depth_within_5cm},
                                {"flagged", c.flagged},
                                {"overlay", c.overlay}}
      .dump();
}

}  // namespace sg3d
