#include "detect/centernet_detector.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include "detect/centernet.h"
#include "geometry/floors.h"
#include "geometry/object_prior.h"
#include "geometry/structure.h"
#include "raycast/raycast_scene.h"
#include "util/error.h"

namespace sg3d {
namespace {

class CenterNetDetector : public Detector {
 public:
  CenterNetDetector(const CenterNetOptions& o, Mesh mesh)
      : options_(o),
        net_(o.model_dir.empty() ? DefaultCenterNetDir() : o.model_dir,
             ParseCenterNetRuntime(o.runtime), o.input) {
    if (mesh.NumFaces() > 0) {
      for (const FloorLevel& f : DetectFloors(mesh, FloorOptions{})) floor_z_.push_back(f.z_floor);
      structure_ = StructureFaces(mesh);
      scene_ = std::make_unique<RaycastScene>(mesh);
    }
  }

  std::string Name() const override { return "centernet"; }
  bool NeedsImage() const override { return true; }
  void BeginPanorama(const PanoramaInfo& pano, const std::vector<FrameSpec>&) override {
    pose_ = pano.world_from_camera;
  }

  std::vector<Detection> Detect(const FrameInput& frame) const override {
    SG3D_CHECK(frame.image != nullptr);
    std::vector<Detection> out;
    for (Detection& d : net_.Detect(*frame.image, options_.decode_threshold)) {
      std::vector<Eigen::Vector3d> points;
      if (scene_) {
        bool only_structure = false;
        d.mask = DepthLayerMask(*scene_, pose_, frame.spec, d, options_, &points, &structure_,
                                &only_structure);
        // A box that sees the mesh but only its walls, floors and ceilings holds no object.
        if (only_structure && options_.geometry_prior) {
          ++dropped_;
          continue;
        }
      }
      if (d.mask && options_.geometry_prior &&
          !GeometryProblem(d.cls, points, SurfaceAround(*scene_, pose_, frame.spec, d), floor_z_)
               .empty()) {
        ++dropped_;
        continue;
      }
      if (!d.mask) GrabCutMask(*frame.image, &d);
      out.push_back(std::move(d));
    }
    return out;
  }

  std::string Summary() const override {
    if (!options_.geometry_prior) return "";
    return std::to_string(dropped_.load()) + " boxes dropped by the geometry prior";
  }

 private:
  static void GrabCutMask(const Image8& image, Detection* d) {
    const cv::Mat img(image.height, image.width, CV_8UC3, const_cast<uint8_t*>(image.data.data()));
    cv::Rect box(static_cast<int>(d->bbox_x), static_cast<int>(d->bbox_y),
                 static_cast<int>(std::ceil(d->bbox_w)), static_cast<int>(std::ceil(d->bbox_h)));
    box &= cv::Rect(0, 0, image.width, image.height);
    if (box.width < 4 || box.height < 4) return;  // too small to segment: the box stands
    cv::Mat mask, bgd, fgd;
    cv::grabCut(img, mask, box, bgd, fgd, 3, cv::GC_INIT_WITH_RECT);
    cv::Mat fg = (mask == cv::GC_FGD) | (mask == cv::GC_PR_FGD);
    fg.convertTo(fg, CV_8U, 1.0 / 255);
    if (cv::countNonZero(fg) == 0) return;
    d->mask = EncodeMask(fg.data, image.height, image.width);
  }

  CenterNetOptions options_;
  CenterNet net_;
  std::unique_ptr<RaycastScene> scene_;
  std::vector<double> floor_z_;  // storeys' walking surfaces, m
  std::vector<bool> structure_;  // per mesh face: wall, floor or ceiling (geometry/structure.h)
  mutable std::atomic<size_t> dropped_{0};
  Pose pose_;
};

}  // namespace

std::vector<Eigen::Vector3d> SurfaceAround(const RaycastScene& scene, const Pose& pose,
                                           const FrameSpec& spec, const Detection& box) {
  const double margin = std::max(8.0, 0.15 * std::max(box.bbox_w, box.bbox_h));
  const double x0 = box.bbox_x - margin, y0 = box.bbox_y - margin;
  const double x1 = box.bbox_x + box.bbox_w + margin, y1 = box.bbox_y + box.bbox_h + margin;
  const Eigen::Matrix3d world_from_frame = pose.rotation.toRotationMatrix() * spec.PanoFromFrame();
  const PinholeModel model = spec.Model();
  std::vector<Ray> rays;
  auto add = [&](double x, double y) {
    if (x < 0 || y < 0 || x >= spec.Width() || y >= spec.Height()) return;  // outside the frame
    Ray r;
    r.origin = pose.position.cast<float>();
    r.direction = (world_from_frame * model.PixelToRay(x, y)).cast<float>();
    rays.push_back(r);
  };
  const int n = 48;  // samples per side
  for (int k = 0; k < n; ++k) {
    const double t = (k + 0.5) / n;
    add(x0 + t * (x1 - x0), y0), add(x0 + t * (x1 - x0), y1);
    add(x0, y0 + t * (y1 - y0)), add(x1, y0 + t * (y1 - y0));
  }
  std::vector<Eigen::Vector3d> out;
  const std::vector<RayHit> hits = scene.FirstHits(rays);
  for (size_t i = 0; i < hits.size(); ++i) {
    if (hits[i].face != kInvalidFace) {
      out.push_back((rays[i].origin + hits[i].t * rays[i].direction).cast<double>());
    }
  }
  return out;
}

std::string GeometryProblem(const std::string& cls, const std::vector<Eigen::Vector3d>& points,
                            const std::vector<Eigen::Vector3d>& around,
                            const std::vector<double>& floor_z) {
  const SurfaceShape shape = ShapeOfPoints(points);
  if (std::string why = LengthProblem(cls, shape); !why.empty()) return why;
  if (shape.thickness >= kFlatThickness || points.empty()) return "";
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const Eigen::Vector3d& p : points) centre += p;
  centre /= static_cast<double>(points.size());
  if (IsHorizontal(shape)) {
    for (double f : floor_z) {
      if (std::abs(centre.z() - f) <= kFloorTolerance) return "the floor, not a " + cls;
    }
  }
  const std::string flat = FlatProblem(cls, shape);
  if (flat.empty()) return "";
  // A flat face of an object (a refrigerator's door seen head-on) ends where its box ends; a
  // wall or a floor goes on past it. Only the second is not the object.
  size_t on_plane = 0;
  for (const Eigen::Vector3d& p : around) {
    on_plane += std::abs((p - centre).dot(shape.normal)) < kPlaneContinues;
  }
  if (around.empty() || 2 * on_plane < around.size()) return "";
  return flat + ", and part of a larger flat surface";
}

std::optional<Rle> DepthLayerMask(const RaycastScene& scene, const Pose& pose,
                                  const FrameSpec& spec, const Detection& box,
                                  const CenterNetOptions& options,
                                  std::vector<Eigen::Vector3d>* points,
                                  const std::vector<bool>* structure, bool* only_structure) {
  if (only_structure) *only_structure = false;
  const int fw = spec.Width(), fh = spec.Height();
  const int x0 = std::max(0, static_cast<int>(box.bbox_x));
  const int y0 = std::max(0, static_cast<int>(box.bbox_y));
  const int x1 = std::min(fw, static_cast<int>(std::ceil(box.bbox_x + box.bbox_w)));
  const int y1 = std::min(fh, static_cast<int>(std::ceil(box.bbox_y + box.bbox_h)));
  if (x1 <= x0 || y1 <= y0) return std::nullopt;
  const Eigen::Matrix3d world_from_frame = pose.rotation.toRotationMatrix() * spec.PanoFromFrame();
  const PinholeModel model = spec.Model();
  std::vector<Ray> rays;
  rays.reserve(static_cast<size_t>(x1 - x0) * (y1 - y0));
  for (int y = y0; y < y1; ++y) {
    for (int x = x0; x < x1; ++x) {
      Ray r;
      r.origin = pose.position.cast<float>();
      r.direction = (world_from_frame * model.PixelToRay(x + 0.5, y + 0.5)).cast<float>();
      rays.push_back(r);
    }
  }
  std::vector<RayHit> hits = scene.FirstHits(rays);
  bool saw_mesh = false;
  if (structure) {  // walls, floors and ceilings are no object's: as if the ray saw nothing
    for (RayHit& h : hits) {
      if (h.face != kInvalidFace && h.face < structure->size() && (*structure)[h.face]) {
        h = RayHit{};
        saw_mesh = true;
      }
    }
  }
  std::vector<float> depths;
  for (const RayHit& h : hits) {
    if (h.face != kInvalidFace) depths.push_back(h.t);
  }
  if (depths.empty()) {
    if (only_structure) *only_structure = saw_mesh;
    return std::nullopt;
  }
  // The dominant depth: the fullest bin of a histogram whose bins widen with distance.
  std::sort(depths.begin(), depths.end());
  const float median = depths[depths.size() / 2];
  const float bin = std::max(0.05f, static_cast<float>(options.bin_fraction) * median);
  size_t best = 0, best_start = 0;
  for (size_t i = 0, j = 0; i < depths.size(); ++i) {
    while (depths[i] - depths[j] > bin) ++j;
    if (i - j + 1 > best) {
      best = i - j + 1;
      best_start = j;
    }
  }
  const float mode = 0.5f * (depths[best_start] + depths[best_start + best - 1]);
  // Keep the layer around it as deep as the object is wide at that distance.
  const float width_m = static_cast<float>(box.bbox_w * mode / model.fx());
  const float half = std::max(static_cast<float>(options.min_half_depth_m),
                              static_cast<float>(options.depth_extent) * width_m);
  const float best_lo = mode - half, best_hi = mode + half;
  const int bw = x1 - x0, bh = y1 - y0;
  auto in_layer = [&](size_t i) {
    return hits[i].face != kInvalidFace && hits[i].t >= best_lo && hits[i].t <= best_hi;
  };
  std::vector<uint8_t> keep(hits.size(), 0);
  for (size_t i = 0; i < hits.size(); ++i) keep[i] = in_layer(i);
  if (structure) {
    // The largest 4-connected piece of the layer, neighbours joined where their depths differ
    // by less than kJump of the nearer (a depth jump is an outline).
    constexpr float kJump = 0.03f;
    std::vector<int> piece(hits.size(), -1);
    std::vector<size_t> size, stack;
    for (size_t seed = 0; seed < hits.size(); ++seed) {
      if (!keep[seed] || piece[seed] >= 0) continue;
      const int id = static_cast<int>(size.size());
      size.push_back(0);
      piece[seed] = id;
      stack.assign(1, seed);
      while (!stack.empty()) {
        const size_t i = stack.back();
        stack.pop_back();
        ++size[id];
        const int x = static_cast<int>(i % bw), y = static_cast<int>(i / bw);
        const int nx[4] = {x - 1, x + 1, x, x}, ny[4] = {y, y, y - 1, y + 1};
        for (int q = 0; q < 4; ++q) {
          if (nx[q] < 0 || nx[q] >= bw || ny[q] < 0 || ny[q] >= bh) continue;
          const size_t j = static_cast<size_t>(ny[q]) * bw + nx[q];
          if (!keep[j] || piece[j] >= 0) continue;
          if (std::abs(hits[j].t - hits[i].t) > kJump * std::min(hits[j].t, hits[i].t)) continue;
          piece[j] = id;
          stack.push_back(j);
        }
      }
    }
    const int largest =
        static_cast<int>(std::max_element(size.begin(), size.end()) - size.begin());
    for (size_t i = 0; i < hits.size(); ++i) keep[i] = keep[i] && piece[i] == largest;
  }
  cv::Mat m = cv::Mat::zeros(bh, bw, CV_8U);
  size_t kept = 0;
  for (size_t i = 0; i < hits.size(); ++i) {
    if (keep[i]) {
      m.at<uint8_t>(static_cast<int>(i / bw), static_cast<int>(i % bw)) = 1;
      ++kept;
    }
  }
  if (points) {  // every step-th mask pixel's surface point
    points->clear();
    const size_t step = std::max<size_t>(1, (kept + kMaxShapePoints - 1) / kMaxShapePoints);
    size_t i = 0;
    for (size_t j = 0; j < hits.size(); ++j) {
      if (!keep[j] || i++ % step) continue;
      points->push_back((rays[j].origin + hits[j].t * rays[j].direction).cast<double>());
    }
  }
  return EncodeMaskRoi(m.data, x0, y0, m.cols, m.rows, fh, fw);
}

std::unique_ptr<Detector> MakeCenterNetDetector(const CenterNetOptions& options, Mesh mesh) {
  return std::make_unique<CenterNetDetector>(options, std::move(mesh));
}

}  // namespace sg3d
