#include "plot/plot.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "db/mesh_store.h"
#include "db/pose_columns.h"
#include "db/readers.h"
#include "rooms/segment.h"
#include "sql/plot_sql.h"
#include "util/checksum.h"
#include "util/error.h"
#include "util/rle.h"

namespace sg3d {

namespace {

// A fixed colour per scene category (BGR), so that plans of different buildings compare.
cv::Scalar CategoryColour(const std::string& c) {
  static const std::map<std::string, cv::Scalar> colours = {
      {"bathroom", {230, 200, 120}},     {"bedroom", {200, 170, 240}},
      {"childs_room", {160, 200, 250}},  {"closet", {170, 170, 170}},
      {"corridor", {215, 215, 215}},     {"dining_room", {120, 200, 250}},
      {"empty_room", {240, 240, 240}},   {"exercise_room", {150, 230, 150}},
      {"garage", {150, 150, 150}},       {"home_office", {230, 230, 140}},
      {"kitchen", {130, 230, 230}},      {"living_room", {150, 220, 160}},
      {"lobby", {200, 220, 220}},        {"pantry_room", {140, 190, 210}},
      {"playroom", {200, 150, 250}},     {"staircase", {180, 160, 140}},
      {"storage_room", {190, 190, 160}}, {"television_room", {210, 190, 150}},
      {"utility_room", {180, 200, 200}}};
  auto it = colours.find(c);
  return it == colours.end() ? cv::Scalar(235, 235, 235) : it->second;
}

cv::Scalar InstanceColour(int64_t k) {
  // Golden-angle hues: neighbours in id differ visibly.
  const double h = std::fmod(k * 137.508, 360.0);
  cv::Mat3b hsv(1, 1, cv::Vec3b(static_cast<uchar>(h / 2), 200, 255)), bgr;
  cv::cvtColor(hsv, bgr, cv::COLOR_HSV2BGR);
  return {double(bgr(0, 0)[0]), double(bgr(0, 0)[1]), double(bgr(0, 0)[2])};
}

// Labels: text on a white box, centred at its anchor where that box is free, else moved up or
// down by whole label heights to the nearest place where it covers no label drawn before it
// (so that what is drawn first — rooms — is never hidden); kept inside the picture.
class Labels {
 public:
  explicit Labels(cv::Mat& img) : img_(img) {}
  void Add(const std::string& text, cv::Point at, double scale,
           const cv::Scalar& colour = {20, 20, 20}) {
    int base = 0;
    const cv::Size size = cv::getTextSize(text, cv::FONT_HERSHEY_SIMPLEX, scale, 1, &base);
    auto box_at = [&](int dy) {
      cv::Point org(at.x - size.width / 2, at.y + size.height / 2 + dy);
      org.x = std::clamp(org.x, 3, std::max(3, img_.cols - size.width - 3));
      org.y = std::clamp(org.y, size.height + 3, std::max(size.height + 3, img_.rows - base - 3));
      return std::pair{org, cv::Rect(org + cv::Point(-2, -size.height - 2),
                                     org + cv::Point(size.width + 2, base))};
    };
    auto [org, box] = box_at(0);
    const int step = size.height + base + 6;
    for (int k = 1; k <= 8 && Overlaps(box); ++k) {
      for (int dy : {-k * step, k * step}) {
        auto [o, b] = box_at(dy);
        if (!Overlaps(b)) {
          org = o, box = b;
          break;
        }
      }
    }
    cv::rectangle(img_, box, cv::Scalar(255, 255, 255), cv::FILLED);
    cv::putText(img_, text, org, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
    placed_.push_back(box);
  }

 private:
  bool Overlaps(const cv::Rect& r) const {
    for (const cv::Rect& p : placed_) {
      if ((r & p).area() > 0) return true;
    }
    return false;
  }
  cv::Mat& img_;
  std::vector<cv::Rect> placed_;
};

void Write(const cv::Mat& img, const std::string& png) {
  if (!cv::imwrite(png, img)) Fail(png, ": cannot write the picture");
}

}  // namespace

std::array<int, 3> CategoryRgb(const std::string& category) {
  const cv::Scalar c = CategoryColour(category);
  return {static_cast<int>(c[2]), static_cast<int>(c[1]), static_cast<int>(c[0])};
}

std::array<int, 3> InstanceRgb(int64_t id) {
  const cv::Scalar c = InstanceColour(id);
  return {static_cast<int>(c[2]), static_cast<int>(c[1]), static_cast<int>(c[0])};
}

namespace {

// The outline of what `draw` paints on a raster of `cell` metres over [lo, hi] (a cell of margin),
// as rings in world metres: OpenCV's contours with their holes, simplified to a cell. The raster
// is at most 4096 cells a side (the cell grows for a larger room).
template <typename Draw>
std::vector<std::vector<Eigen::Vector2d>> Outline(Eigen::Vector2d lo, Eigen::Vector2d hi,
                                                  double cell, Draw draw) {
  constexpr int kMaxSide = 4096;
  cell = std::max(cell, (hi - lo).maxCoeff() / (kMaxSide - 4));
  lo -= Eigen::Vector2d::Constant(2 * cell);
  const int w = static_cast<int>(std::ceil((hi.x() - lo.x()) / cell)) + 3;
  const int h = static_cast<int>(std::ceil((hi.y() - lo.y()) / cell)) + 3;
  cv::Mat raster = cv::Mat::zeros(h, w, CV_8U);
  // Pixel coordinates with 4 fractional bits, as OpenCV's drawing functions take them.
  auto px = [&](const Eigen::Vector2d& p) {
    return cv::Point(static_cast<int>(std::lround((p.x() - lo.x()) / cell * 16)),
                     static_cast<int>(std::lround((p.y() - lo.y()) / cell * 16)));
  };
  draw(raster, px, cell);
  std::vector<std::vector<cv::Point>> contours;
  std::vector<cv::Vec4i> hierarchy;
  cv::findContours(raster, contours, hierarchy, cv::RETR_CCOMP, cv::CHAIN_APPROX_SIMPLE);
  std::vector<std::vector<Eigen::Vector2d>> rings;
  for (const auto& c : contours) {
    std::vector<cv::Point> simple;
    cv::approxPolyDP(c, simple, 1.0, true);
    if (simple.size() < 3) continue;
    std::vector<Eigen::Vector2d> ring;
    for (const cv::Point& q : simple) {
      ring.emplace_back(lo.x() + (q.x + 0.5) * cell, lo.y() + (q.y + 0.5) * cell);
    }
    rings.push_back(std::move(ring));
  }
  return rings;
}

void Extent(const std::vector<Eigen::Vector2d>& points, Eigen::Vector2d* lo, Eigen::Vector2d* hi) {
  *lo = Eigen::Vector2d::Constant(INFINITY);
  *hi = Eigen::Vector2d::Constant(-INFINITY);
  for (const Eigen::Vector2d& p : points) *lo = lo->cwiseMin(p), *hi = hi->cwiseMax(p);
}

}  // namespace

std::vector<std::vector<Eigen::Vector2d>> FloorOutline(const std::vector<Eigen::Vector2d>& triangles,
                                                       double cell) {
  if (triangles.size() < 3) return {};
  Eigen::Vector2d lo, hi;
  Extent(triangles, &lo, &hi);
  return Outline(lo, hi, cell, [&](cv::Mat& raster, auto px, double) {
    for (size_t k = 0; k + 2 < triangles.size(); k += 3) {
      const cv::Point t[3] = {px(triangles[k]), px(triangles[k + 1]), px(triangles[k + 2])};
      cv::fillConvexPoly(raster, t, 3, cv::Scalar(255), cv::LINE_8, 4);
    }
  });
}

std::vector<std::vector<Eigen::Vector2d>> WallOutline(const std::vector<Eigen::Vector2d>& triangles,
                                                      double cell, double width) {
  if (triangles.size() < 3) return {};
  Eigen::Vector2d lo, hi;
  Extent(triangles, &lo, &hi);
  return Outline(lo, hi, cell, [&](cv::Mat& raster, auto px, double c) {
    const int thickness = std::max(1, static_cast<int>(std::lround(width / c)));
    for (size_t k = 0; k + 2 < triangles.size(); k += 3) {
      int a = 0, b = 1;
      double best = -1;
      for (int i = 0; i < 3; ++i) {
        for (int j = i + 1; j < 3; ++j) {
          const double d = (triangles[k + i] - triangles[k + j]).squaredNorm();
          if (d > best) best = d, a = i, b = j;
        }
      }
      cv::line(raster, px(triangles[k + a]), px(triangles[k + b]), cv::Scalar(255), thickness,
               cv::LINE_8, 4);
    }
  });
}

FloorPlan ReadFloorPlan(db::Database& db, int number) {
  db::Statement fl = db.Prepare(sql::kPlotFloor);
  fl.BindAll(number);
  if (!fl.Step()) {
    db::Statement n = db.Prepare(sql::kPlotFloorNumbers);
    n.Step();
    Fail(db.path(), ": no floor ", number,
         " (floors: ", n.IsNull(0) ? std::string("none, run the rooms stage") : n.Text(0), ")");
  }
  FloorPlan plan;
  plan.number = number;
  plan.floor_id = fl.Int(0);
  const double z_floor = fl.Double(1);
  const double z_top = fl.IsNull(2) ? z_floor + 2.5 : fl.Double(2);
  plan.building = fl.Text(3);
  const Mesh mesh = db::ReadMesh(db);

  std::map<int64_t, std::vector<uint32_t>> room_faces;
  {
    db::Statement s = db.Prepare(sql::kPlotRoomFaces);
    s.BindAll(plan.floor_id);
    while (s.Step()) {
      if (s.Int(0) < static_cast<int64_t>(mesh.NumFaces())) {
        room_faces[s.Int(1)].push_back(static_cast<uint32_t>(s.Int(0)));
      }
    }
  }
  db::Statement r = db.Prepare(sql::kPlotRooms);
  r.BindAll(plan.floor_id);
  while (r.Step()) {
    PlanRoom room;
    room.id = r.Int(0);
    room.name = r.Text(1);
    room.category = r.IsNull(2) ? "" : r.Text(2);
    room.confidence = r.OptDouble(3);
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    double area = 0;
    for (uint32_t f : room_faces[room.id]) {
      for (int k = 0; k < 3; ++k) {
        plan.bounds.extend(Eigen::Vector2d(mesh.FaceVertex(f, k).head<2>()));
      }
      if (IsFloorFace(mesh, f, z_floor)) {
        for (int k = 0; k < 3; ++k) room.floor.push_back(mesh.FaceVertex(f, k).head<2>());
        sum += mesh.FaceArea(f) * mesh.FaceCentroid(f).head<2>();
        area += mesh.FaceArea(f);
      } else if (std::abs(mesh.FaceNormal(f).z()) <= 0.3) {
        // Vertical faces above the furniture and below the ceiling: walls.
        const double zc = mesh.FaceCentroid(f).z();
        if (zc < z_floor + 1.2 || zc > z_top) continue;
        for (int k = 0; k < 3; ++k) room.walls.push_back(mesh.FaceVertex(f, k).head<2>());
      }
    }
    if (area > 0) room.label_at = sum / area;
    plan.rooms.push_back(std::move(room));
  }
  if (plan.bounds.isEmpty()) Fail(db.path(), ": floor ", number, " has no room faces to draw");
  db::Statement ob = db.Prepare(sql::kPlotObjects);
  ob.BindAll(plan.floor_id);
  while (ob.Step()) {
    PlanObject o;
    o.id = ob.Int(0);
    o.cls = ob.Text(1);
    o.centre = {ob.Double(2), ob.Double(3)};
    const double sx = ob.Double(4), sy = ob.Double(5);
    const double angle = 2 * std::atan2(ob.Double(7), ob.Double(6));  // about +z only
    const Eigen::Vector2d ax(std::cos(angle), std::sin(angle)), ay(-ax.y(), ax.x());
    int k = 0;
    for (const auto& [u, v] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
      o.corners[k++] = o.centre + 0.5 * u * sx * ax + 0.5 * v * sy * ay;
    }
    plan.objects.push_back(o);
  }
  db::Statement cam = db.Prepare(sql::kPlotCameras);
  cam.BindAll(plan.floor_id);
  while (cam.Step()) {
    const Pose pose = db::PoseColumns(cam, 2);
    PlanCamera c;
    c.id = cam.Int(0);
    c.name = cam.Text(1);
    c.at = pose.position.head<2>();
    const Eigen::Vector3d forward = pose.rotation * Eigen::Vector3d::UnitZ();
    c.forward = forward.head<2>().norm() > 1e-9 ? Eigen::Vector2d(forward.head<2>().normalized())
                                                : Eigen::Vector2d(0, 1);
    c.pinhole = cam.Int(9) != 0;
    c.fov_deg = cam.Double(10);
    plan.cameras.push_back(c);
  }
  return plan;
}

void PlotFloorPlan(db::Database& db, int number, const std::string& png, const PlanOptions& o) {
  const FloorPlan plan = ReadFloorPlan(db, number);
  const Eigen::AlignedBox2d& bounds = plan.bounds;
  const double margin = 0.6, s = o.pixels_per_metre;
  const int title = 40;
  const int w = static_cast<int>((bounds.sizes().x() + 2 * margin) * s);
  const int h = static_cast<int>((bounds.sizes().y() + 2 * margin) * s) + title;
  if (w > 8000 || h > 8000) Fail("plot: the plan would be ", w, "x", h, " pixels; lower the scale");
  auto px = [&](const Eigen::Vector2d& p) {
    return cv::Point(static_cast<int>((p.x() - bounds.min().x() + margin) * s),
                     h - static_cast<int>((p.y() - bounds.min().y() + margin) * s));
  };
  cv::Mat3b img(h, w, cv::Vec3b(255, 255, 255));

  // Rooms: floor faces filled by category; what stands up to the ceiling (walls) in dark grey.
  for (const PlanRoom& room : plan.rooms) {
    const cv::Scalar colour = CategoryColour(room.category);
    for (size_t k = 0; k + 2 < room.floor.size(); k += 3) {
      cv::Point tri[3] = {px(room.floor[k]), px(room.floor[k + 1]), px(room.floor[k + 2])};
      cv::fillConvexPoly(img, tri, 3, colour, cv::LINE_8);
    }
  }
  for (const PlanRoom& room : plan.rooms) {
    for (size_t k = 0; k + 2 < room.walls.size(); k += 3) {
      const std::vector<cv::Point> tri = {px(room.walls[k]), px(room.walls[k + 1]),
                                          px(room.walls[k + 2])};
      cv::polylines(img, tri, true, cv::Scalar(70, 70, 70), 2);
    }
  }
  // Objects: oriented box footprints, labelled by class (after the rooms' labels).
  struct ObjectLabel {
    std::string text;
    cv::Point at;
    cv::Scalar colour;
  };
  std::vector<ObjectLabel> object_labels;
  for (const PlanObject& ob : plan.objects) {
    std::vector<cv::Point> box;
    for (const Eigen::Vector2d& c : ob.corners) box.push_back(px(c));
    const cv::Scalar colour = InstanceColour(ob.id);
    cv::polylines(img, box, true, colour * 0.6, 2, cv::LINE_AA);
    object_labels.push_back({ob.cls + " #" + std::to_string(ob.id), px(ob.centre), colour * 0.5});
  }
  // Cameras: a panorama is a dot, its name and the direction of its centre column (camera +z);
  // a posed image (hundreds of them on a walk) its horizontal field of view, 0.4 m deep, thin
  // and unnamed.
  for (const PlanCamera& c : plan.cameras) {
    const cv::Point at = px(c.at);
    if (c.pinhole) {
      const double half = 0.5 * std::min(c.fov_deg, 170.0) * M_PI / 180;
      auto edge = [&](double a) {
        const Eigen::Rotation2Dd r(a);
        return px(c.at + 0.4 / std::cos(half) * (r * c.forward));
      };
      const cv::Point l = edge(half), rr = edge(-half);
      const cv::Scalar tint(90, 90, 230);
      cv::line(img, at, l, tint, 1, cv::LINE_AA);
      cv::line(img, at, rr, tint, 1, cv::LINE_AA);
      cv::line(img, l, rr, tint, 1, cv::LINE_AA);
      continue;
    }
    cv::arrowedLine(img, at, px(c.at + 0.5 * c.forward), cv::Scalar(0, 0, 200), 2, cv::LINE_AA, 0,
                    0.3);
    cv::circle(img, at, 5, cv::Scalar(0, 0, 200), cv::FILLED, cv::LINE_AA);
    cv::putText(img, c.name, at + cv::Point(7, -7), cv::FONT_HERSHEY_SIMPLEX, 0.4,
                cv::Scalar(0, 0, 160), 1, cv::LINE_AA);
  }
  Labels labels(img);
  for (const PlanRoom& r : plan.rooms) {
    if (!r.label_at) continue;
    std::string text = r.name + ": " + (r.category.empty() ? "?" : r.category);
    if (r.confidence) text += " (" + std::to_string(*r.confidence).substr(0, 4) + ")";
    labels.Add(text, px(*r.label_at), 0.55);
  }
  for (const ObjectLabel& l : object_labels) labels.Add(l.text, l.at, 0.33, l.colour);
  cv::putText(img,
              plan.building + " - floor " + std::to_string(number) +
                  "  (1 m = " + std::to_string(static_cast<int>(s)) + " px, north up)",
              {10, 28}, cv::FONT_HERSHEY_SIMPLEX, 0.7, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  Write(img, png);
}

void PlotPanorama(db::Database& db, int64_t camera_id, const std::string& png,
                  const std::string& stage_in) {
  db::Statement c = db.Prepare(sql::kPlotCamera);
  c.BindAll(camera_id);
  if (!c.Step()) Fail(db.path(), ": no camera with id ", camera_id);
  const int w = static_cast<int>(c.Int(1)), h = static_cast<int>(c.Int(2));
  const std::string path = c.IsNull(3) ? "" : c.Text(3);
  if (!path.empty()) VerifyFileChecksum(path, c.Text(5));
  cv::Mat3b img = cv::imread(path, cv::IMREAD_COLOR);
  if (img.empty())
    Fail(path, ": cannot read the image of camera ", camera_id, " (", c.Text(0), ")");
  if (img.cols != w || img.rows != h) {
    Fail(path, ": is ", img.cols, "x", img.rows, " but camera ", camera_id, " says ", w, "x", h);
  }
  std::string stage = stage_in;
  if (stage.empty()) {
    for (const char* s : {"project", "aggregate", "ground_truth"}) {
      db::Statement p = db.Prepare(sql::kPlotStagePresent);
      p.BindAll(camera_id, std::string(s));
      p.Step();
      if (p.Int(0) > 0) {
        stage = s;
        break;
      }
    }
    if (stage.empty()) stage = "project";
  }
  cv::Mat3b overlay = img.clone();
  struct Tag {
    std::string text;
    cv::Point at;
    cv::Scalar colour;
  };
  std::vector<Tag> tags;
  std::vector<std::vector<cv::Point>> outlines;
  std::vector<cv::Scalar> outline_colours;
  db::InstanceReader reader(db);
  int64_t k = 0;
  for (const db::InstanceRow& in : reader.Of(camera_id, w, h, stage)) {
    std::vector<uint8_t> bits = DecodeMask(in.mask);  // row-major 0/1
    cv::Mat1b mask(h, w, bits.data());
    mask *= 255;
    const int64_t key = in.object_id.value_or(1000 + k);
    const cv::Scalar colour = InstanceColour(key);
    overlay.setTo(colour, mask);
    std::vector<std::vector<cv::Point>> contours;
    cv::findContours(mask, contours, cv::RETR_EXTERNAL, cv::CHAIN_APPROX_SIMPLE);
    for (auto& ct : contours) {
      outlines.push_back(std::move(ct));
      outline_colours.push_back(colour * 0.6);
    }
    std::string text = in.cls;
    if (in.object_id) text += " #" + std::to_string(*in.object_id);
    if (in.score) text += " " + std::to_string(*in.score).substr(0, 4);
    int x, y, bw, bh;
    in.mask.BoundingBox(&x, &y, &bw, &bh);
    tags.push_back({text, {x + 40, y + 8}, colour * 0.5});
    ++k;
  }
  cv::addWeighted(overlay, 0.45, img, 0.55, 0, img);
  for (size_t i = 0; i < outlines.size(); ++i) {
    cv::polylines(img, outlines[i], true, outline_colours[i], 2, cv::LINE_AA);
  }
  Labels labels(img);
  for (const Tag& t : tags) labels.Add(t.text, t.at, 0.45, t.colour);
  cv::putText(img, c.Text(0) + " - " + stage + " instances (" + std::to_string(k) + ")", {10, 24},
              cv::FONT_HERSHEY_SIMPLEX, 0.7, cv::Scalar(255, 255, 255), 2, cv::LINE_AA);
  Write(img, png);
}

}  // namespace sg3d
