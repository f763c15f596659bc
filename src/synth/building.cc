#include "synth/building.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <map>

#include "util/error.h"

namespace sg3d::synth {
namespace {

using Eigen::Vector3d;
using Eigen::Vector3f;

constexpr double kWall = kWallThickness;  // two back to back make a 0.1 m wall
constexpr double kDoorWidth = 0.9;
constexpr double kMinRoomSide = 2.2;

// --- Floor plan ----------------------------------------------------------------------------

// Splits the footprint into n rectangles (binary space partition of the largest splittable
// rectangle along its longer side), so rooms tile the floor without gaps.
std::vector<Rect> SplitFootprint(const Rect& footprint, int n, Random* random) {
  std::vector<Rect> rects{footprint};
  while (static_cast<int>(rects.size()) < n) {
    std::sort(rects.begin(), rects.end(),
              [](const Rect& a, const Rect& b) { return a.Area() > b.Area(); });
    bool split = false;
    for (size_t i = 0; i < rects.size() && !split; ++i) {
      const Rect r = rects[i];
      const bool along_x = r.Width() >= r.Depth();
      const double len = along_x ? r.Width() : r.Depth();
      if (len < 2 * kMinRoomSide) continue;
      double t = random->Uniform(0.35, 0.65) * len;
      t = std::clamp(t, kMinRoomSide, len - kMinRoomSide);
      Rect a = r, b = r;
      if (along_x) {
        a.x1 = b.x0 = r.x0 + t;
      } else {
        a.y1 = b.y0 = r.y0 + t;
      }
      rects[i] = a;
      rects.push_back(b);
      split = true;
    }
    if (!split) break;  // no rectangle is large enough: fewer rooms than asked
  }
  std::sort(rects.begin(), rects.end(), [](const Rect& a, const Rect& b) {
    return a.y0 < b.y0 - 1e-9 || (std::abs(a.y0 - b.y0) < 1e-9 && a.x0 < b.x0);
  });
  return rects;
}

// A door in every wall that two rooms share over at least 1.4 m.
void AddDoors(std::vector<RoomPlan>* rooms, size_t first, Random* random) {
  for (size_t i = first; i < rooms->size(); ++i) {
    for (size_t j = first; j < rooms->size(); ++j) {
      if (i == j) continue;
      RoomPlan& a = (*rooms)[i];
      RoomPlan& b = (*rooms)[j];
      double lo, hi;
      int edge_a, edge_b;
      if (std::abs(a.rect.x1 - b.rect.x0) < 1e-6) {
        lo = std::max(a.rect.y0, b.rect.y0);
        hi = std::min(a.rect.y1, b.rect.y1);
        edge_a = 1;
        edge_b = 0;
      } else if (std::abs(a.rect.y1 - b.rect.y0) < 1e-6) {
        lo = std::max(a.rect.x0, b.rect.x0);
        hi = std::min(a.rect.x1, b.rect.x1);
        edge_a = 3;
        edge_b = 2;
      } else {
        continue;
      }
      if (hi - lo < kDoorWidth + 0.5) continue;
      const double c = random->Uniform(lo + 0.25 + kDoorWidth / 2, hi - 0.25 - kDoorWidth / 2);
      a.doors.push_back({edge_a, c - kDoorWidth / 2, c + kDoorWidth / 2});
      b.doors.push_back({edge_b, c - kDoorWidth / 2, c + kDoorWidth / 2});
    }
  }
}

void AssignCategories(std::vector<RoomPlan>* rooms, size_t first, int floor) {
  std::vector<size_t> order;
  for (size_t i = first; i < rooms->size(); ++i) order.push_back(i);
  std::sort(order.begin(), order.end(),
            [&](size_t a, size_t b) { return (*rooms)[a].rect.Area() > (*rooms)[b].rect.Area(); });
  static const char* kGround[] = {"living_room", "kitchen",     "bedroom",
                                  "dining_room", "home_office", "bedroom"};
  static const char* kUpper[] = {"bedroom",     "home_office", "bedroom",
                                 "living_room", "bedroom",     "home_office"};
  const char** names = floor == 0 ? kGround : kUpper;
  for (size_t k = 0; k < order.size(); ++k) (*rooms)[order[k]].category = names[k % 6];
  if (order.size() >= 3) (*rooms)[order.back()].category = "bathroom";
  for (size_t k = 1; k + 1 < order.size(); ++k) {
    const Rect& r = (*rooms)[order[k]].rect;
    const double aspect = std::max(r.Width(), r.Depth()) / std::min(r.Width(), r.Depth());
    if (aspect > 2.6) (*rooms)[order[k]].category = "corridor";
  }
}

// --- Furniture catalogue -------------------------------------------------------------------

enum class Where { kWall, kCenter, kOn, kWallHigh, kAround };

struct Item {
  const char* cls;
  int min, max;
  Where where;
};

const std::map<std::string, std::vector<Item>>& Programs() {
  static const std::map<std::string, std::vector<Item>> programs = {
      {"kitchen",
       {{"refrigerator", 1, 1, Where::kWall},
        {"oven", 1, 1, Where::kWall},
        {"sink", 1, 1, Where::kWall},
        {"counter", 1, 2, Where::kWall},
        {"dining table", 0, 1, Where::kCenter},
        {"chair", 2, 4, Where::kAround},
        {"microwave", 1, 1, Where::kOn},
        {"toaster", 0, 1, Where::kOn},
        {"bottle", 0, 2, Where::kOn},
        {"bowl", 0, 2, Where::kOn},
        {"cup", 0, 2, Where::kOn},
        {"potted plant", 0, 1, Where::kWall},
        {"clock", 0, 1, Where::kWallHigh}}},
      {"living_room",
       {{"couch", 1, 2, Where::kWall},
        {"tv", 1, 1, Where::kWallHigh},
        {"dining table", 0, 1, Where::kCenter},
        {"shelf", 0, 1, Where::kWall},
        {"chair", 0, 2, Where::kWall},
        {"potted plant", 1, 2, Where::kWall},
        {"vase", 0, 1, Where::kOn},
        {"book", 1, 3, Where::kOn},
        {"clock", 0, 1, Where::kWallHigh}}},
      {"bedroom",
       {{"bed", 1, 1, Where::kWall},
        {"wardrobe", 0, 1, Where::kWall},
        {"chair", 0, 1, Where::kWall},
        {"suitcase", 0, 1, Where::kWall},
        {"potted plant", 0, 1, Where::kWall},
        {"tv", 0, 1, Where::kWallHigh},
        {"clock", 0, 1, Where::kWallHigh},
        {"teddy bear", 0, 1, Where::kOn},
        {"book", 0, 2, Where::kOn}}},
      {"bathroom",
       {{"toilet", 1, 1, Where::kWall},
        {"sink", 1, 1, Where::kWall},
        {"bottle", 0, 2, Where::kOn}}},
      {"dining_room",
       {{"dining table", 1, 1, Where::kCenter},
        {"chair", 4, 6, Where::kAround},
        {"potted plant", 0, 2, Where::kWall},
        {"vase", 0, 1, Where::kOn},
        {"bowl", 0, 2, Where::kOn},
        {"cup", 0, 2, Where::kOn},
        {"clock", 0, 1, Where::kWallHigh}}},
      {"home_office",
       {{"desk", 1, 1, Where::kWall},
        {"chair", 1, 1, Where::kAround},
        {"shelf", 0, 1, Where::kWall},
        {"potted plant", 0, 1, Where::kWall},
        {"laptop", 1, 1, Where::kOn},
        {"book", 1, 3, Where::kOn},
        {"tv", 0, 1, Where::kWallHigh},
        {"clock", 0, 1, Where::kWallHigh}}},
      {"corridor",
       {{"potted plant", 0, 1, Where::kWall},
        {"bench", 0, 1, Where::kWall},
        {"clock", 0, 1, Where::kWallHigh}}},
  };
  return programs;
}

// Background furniture: geometry without a COCO class (counters, shelves, wardrobes).
bool IsBackground(const std::string& cls) {
  return cls == "counter" || cls == "shelf" || cls == "wardrobe";
}
// A "desk" is a COCO dining table placed against a wall.
std::string CocoClass(const std::string& cls) { return cls == "desk" ? "dining table" : cls; }

// Width (along the wall), depth, height in metres.
Vector3d SampleDims(const std::string& cls, Random* r) {
  auto u = [&](double lo, double hi) { return r->Uniform(lo, hi); };
  if (cls == "bed") return {u(1.4, 1.8), u(1.95, 2.1), 0.55};
  if (cls == "couch") return {u(1.6, 2.3), u(0.85, 0.95), u(0.8, 0.9)};
  if (cls == "chair") return {u(0.45, 0.5), u(0.48, 0.55), u(0.85, 0.95)};
  if (cls == "dining table") return {u(1.2, 1.8), u(0.8, 1.0), 0.75};
  if (cls == "desk") return {u(1.2, 1.4), u(0.6, 0.7), 0.75};
  if (cls == "toilet") return {u(0.38, 0.42), u(0.62, 0.7), u(0.75, 0.8)};
  if (cls == "sink") return {u(0.5, 0.8), u(0.45, 0.55), u(0.85, 0.9)};
  if (cls == "tv") {
    const double w = u(0.9, 1.4);
    return {w, 0.06, 0.58 * w};
  }
  if (cls == "refrigerator") return {u(0.6, 0.8), u(0.65, 0.75), u(1.7, 1.9)};
  if (cls == "oven") return {0.6, 0.6, u(0.88, 0.92)};
  if (cls == "microwave") return {u(0.45, 0.55), u(0.33, 0.4), u(0.28, 0.32)};
  if (cls == "potted plant") {
    const double w = u(0.4, 0.6);
    return {w, w, u(0.7, 1.3)};
  }
  if (cls == "vase") {
    const double w = u(0.12, 0.2);
    return {w, w, u(0.2, 0.35)};
  }
  if (cls == "book") return {u(0.14, 0.18), u(0.2, 0.26), u(0.03, 0.05)};
  if (cls == "laptop") return {u(0.32, 0.36), u(0.22, 0.25), 0.22};
  if (cls == "clock") {
    const double w = u(0.25, 0.35);
    return {w, 0.05, w};
  }
  if (cls == "bottle") {
    const double w = u(0.07, 0.09);
    return {w, w, u(0.25, 0.32)};
  }
  if (cls == "bowl") {
    const double w = u(0.16, 0.24);
    return {w, w, u(0.06, 0.08)};
  }
  if (cls == "cup") return {0.08, 0.08, u(0.09, 0.11)};
  if (cls == "bench") return {u(1.0, 1.4), u(0.35, 0.45), 0.45};
  if (cls == "teddy bear") {
    const double s = u(0.3, 0.45);
    return {0.7 * s, 0.6 * s, s};
  }
  if (cls == "suitcase") return {u(0.4, 0.5), u(0.22, 0.28), u(0.6, 0.7)};
  if (cls == "toaster") return {u(0.28, 0.32), u(0.17, 0.2), u(0.19, 0.22)};
  if (cls == "counter") return {u(1.2, 2.4), 0.6, 0.9};
  if (cls == "shelf") return {u(0.8, 1.2), 0.35, u(0.9, 1.2)};
  if (cls == "wardrobe") return {u(1.0, 1.6), 0.6, 2.0};
  throw InternalError(__FILE__, __LINE__, "no dimensions for " + cls);
}

// Height of the top surface that can hold small objects, or < 0 for none.
double SupportHeight(const std::string& cls, const Vector3d& d) {
  if (cls == "dining table" || cls == "desk" || cls == "counter" || cls == "shelf") return d.z();
  if (cls == "bed") return d.z();
  return -1;
}

Vector3f Jitter(Random* r, Vector3f rgb, float amount = 0.08f) {
  for (int i = 0; i < 3; ++i) {
    rgb[i] = std::clamp(rgb[i] + static_cast<float>(r->Uniform(-amount, amount)), 0.02f, 0.98f);
  }
  return rgb;
}

// Builds one model in its local frame (x across, y depth with the back at +y/2, z up from 0)
// and places it. Every part keeps the builder's current object/room tag.
void BuildModel(Builder* b, const std::string& cls, const Vector3d& d, const Placement& p,
                Random* r) {
  auto mat = [&](Vector3f rgb, Texture t = Texture::kPlain, float scale = 0.5f) {
    FaceTag tag = b->tag();
    tag.material = b->AddMaterial({Jitter(r, rgb), t, scale});
    b->SetTag(tag);
  };
  const double w = d.x(), dep = d.y(), h = d.z();
  const double hw = w / 2, hd = dep / 2;
  auto box = [&](double x0, double y0, double z0, double x1, double y1, double z1) {
    b->AddBox({x0, y0, z0}, {x1, y1, z1}, p);
  };
  auto legs = [&](double inset, double leg, double height) {
    for (int sx : {-1, 1}) {
      for (int sy : {-1, 1}) {
        const double cx = sx * (hw - inset - leg / 2), cy = sy * (hd - inset - leg / 2);
        box(cx - leg / 2, cy - leg / 2, 0, cx + leg / 2, cy + leg / 2, height);
      }
    }
  };
  const Vector3f wood(0.5f, 0.33f, 0.2f), white(0.9f, 0.9f, 0.88f), dark(0.08f, 0.08f, 0.09f),
      steel(0.65f, 0.66f, 0.68f);
  if (cls == "bed") {
    mat(wood, Texture::kWood, 0.3f);
    box(-hw, -hd, 0, hw, hd, 0.3);
    box(-hw, hd - 0.08, 0, hw, hd, 1.0);  // headboard
    mat({0.82f, 0.84f, 0.9f}, Texture::kFabric, 0.05f);
    box(-hw + 0.03, -hd + 0.03, 0.3, hw - 0.03, hd - 0.1, h);
    mat(white, Texture::kFabric, 0.03f);
    box(-hw + 0.15, hd - 0.5, h, -0.05, hd - 0.15, h + 0.12);
    box(0.05, hd - 0.5, h, hw - 0.15, hd - 0.15, h + 0.12);
  } else if (cls == "couch") {
    static const Vector3f kColors[] = {
        {0.3f, 0.35f, 0.5f}, {0.55f, 0.25f, 0.2f}, {0.4f, 0.4f, 0.38f}, {0.25f, 0.4f, 0.3f}};
    mat(kColors[r->Int(0, 3)], Texture::kFabric, 0.04f);
    box(-hw, -hd, 0.08, hw, hd, 0.45);
    box(-hw, hd - 0.22, 0.45, hw, hd, h);
    box(-hw, -hd, 0.45, -hw + 0.16, hd - 0.22, 0.65);
    box(hw - 0.16, -hd, 0.45, hw, hd - 0.22, 0.65);
    mat(dark);
    legs(0.05, 0.06, 0.08);
  } else if (cls == "chair") {
    r->Chance(0.5) ? mat(wood, Texture::kWood, 0.2f) : mat({0.7f, 0.15f, 0.12f});
    legs(0.02, 0.04, 0.45);
    box(-hw, -hd, 0.45, hw, hd, 0.5);
    box(-hw, hd - 0.04, 0.5, hw, hd, h);
  } else if (cls == "dining table" || cls == "desk") {
    mat({0.65f, 0.48f, 0.3f}, Texture::kWood, 0.4f);
    box(-hw, -hd, h - 0.04, hw, hd, h);
    legs(0.05, 0.06, h - 0.04);
  } else if (cls == "toilet") {
    mat(white);
    b->AddCylinder({0, -hd + 0.22, 0}, Vector3d::UnitZ(), 0.19, 0.4, p);
    box(-hw, hd - 0.2, 0.0, hw, hd, h);
  } else if (cls == "sink") {
    mat({0.85f, 0.83f, 0.78f}, Texture::kWood, 0.3f);
    box(-hw, -hd, 0, hw, hd, h - 0.05);
    mat(white);
    box(-hw, -hd, h - 0.05, hw, hd, h);
    mat(steel);
    b->AddCylinder({0, hd - 0.08, h}, Vector3d::UnitZ(), 0.02, 0.2, p, 10);
  } else if (cls == "tv") {
    mat(dark);
    box(-hw, -hd, 0, hw, hd, h);
    FaceTag tag = b->tag();
    tag.material = b->AddMaterial({Vector3f(0.1f, 0.15f, 0.3f), Texture::kScreen, 1.0f});
    b->SetTag(tag);
    box(-hw + 0.03, -hd - 0.003, 0.03, hw - 0.03, -hd, h - 0.03);
  } else if (cls == "refrigerator") {
    mat({0.88f, 0.88f, 0.9f}, Texture::kNoise, 0.2f);
    box(-hw, -hd, 0, hw, hd, h);
    mat(steel);
    box(hw - 0.1, -hd - 0.04, h * 0.45, hw - 0.07, -hd, h * 0.9);
  } else if (cls == "oven") {
    mat(steel, Texture::kNoise, 0.2f);
    box(-hw, -hd, 0, hw, hd, h);
    mat(dark);
    box(-hw + 0.08, -hd - 0.005, 0.15, hw - 0.08, -hd, h - 0.25);
  } else if (cls == "microwave") {
    mat({0.85f, 0.85f, 0.85f});
    box(-hw, -hd, 0, hw, hd, h);
    mat(dark);
    box(-hw + 0.04, -hd - 0.003, 0.05, hw * 0.4, -hd, h - 0.05);
  } else if (cls == "potted plant") {
    mat({0.7f, 0.35f, 0.2f});
    b->AddCylinder({0, 0, 0}, Vector3d::UnitZ(), 0.32 * w, 0.35 * h, p);
    mat({0.2f, 0.5f, 0.2f}, Texture::kLeaves, 0.05f);
    b->AddEllipsoid({0, 0, 0.62 * h}, {0.5 * w, 0.5 * w, 0.38 * h}, p);
  } else if (cls == "vase") {
    mat({0.2f, 0.35f, 0.7f});
    b->AddCylinder({0, 0, 0}, Vector3d::UnitZ(), w / 2, h, p, 16);
  } else if (cls == "book") {
    static const Vector3f kColors[] = {
        {0.7f, 0.1f, 0.1f}, {0.1f, 0.3f, 0.6f}, {0.9f, 0.8f, 0.2f}, {0.15f, 0.5f, 0.25f}};
    mat(kColors[r->Int(0, 3)]);
    box(-hw, -hd, 0, hw, hd, h);
  } else if (cls == "laptop") {
    mat({0.6f, 0.6f, 0.62f});
    box(-hw, -hd, 0, hw, hd, 0.02);
    box(-hw, hd - 0.01, 0.02, hw, hd, h);
    FaceTag tag = b->tag();
    tag.material = b->AddMaterial({Vector3f(0.15f, 0.2f, 0.35f), Texture::kScreen, 1.0f});
    b->SetTag(tag);
    box(-hw + 0.01, hd - 0.012, 0.03, hw - 0.01, hd - 0.01, h - 0.01);
  } else if (cls == "clock") {
    mat(dark);
    b->AddCylinder({0, hd, h / 2}, -Vector3d::UnitY(), w / 2, dep, p, 24);
    mat(white);
    b->AddCylinder({0, -hd, h / 2}, -Vector3d::UnitY(), w / 2 - 0.02, 0.003, p, 24);
  } else if (cls == "bottle") {
    mat({0.2f, 0.5f, 0.3f});
    b->AddCylinder({0, 0, 0}, Vector3d::UnitZ(), w / 2, 0.65 * h, p, 12);
    b->AddCylinder({0, 0, 0.65 * h}, Vector3d::UnitZ(), w / 5, 0.35 * h, p, 8);
  } else if (cls == "bowl") {
    mat({0.92f, 0.9f, 0.85f});
    b->AddCylinder({0, 0, 0}, Vector3d::UnitZ(), w / 2, h, p, 16);
  } else if (cls == "cup") {
    mat({0.8f, 0.2f, 0.15f});
    b->AddCylinder({0, 0, 0}, Vector3d::UnitZ(), w / 2, h, p, 12);
  } else if (cls == "bench") {
    mat(wood, Texture::kWood, 0.3f);
    box(-hw, -hd, h - 0.05, hw, hd, h);
    box(-hw, -hd, 0, -hw + 0.05, hd, h - 0.05);
    box(hw - 0.05, -hd, 0, hw, hd, h - 0.05);
  } else if (cls == "teddy bear") {
    mat({0.55f, 0.38f, 0.2f}, Texture::kFabric, 0.02f);
    b->AddEllipsoid({0, 0, 0.3 * h}, {0.5 * w, 0.5 * dep, 0.3 * h}, p);
    b->AddEllipsoid({0, 0, 0.78 * h}, {0.3 * w, 0.35 * dep, 0.22 * h}, p);
  } else if (cls == "suitcase") {
    mat({0.15f, 0.15f, 0.2f});
    box(-hw, -hd, 0.03, hw, hd, h);
    mat(steel);
    box(-0.08, -0.02, h, 0.08, 0.02, h + 0.04);
  } else if (cls == "toaster") {
    mat(steel);
    box(-hw, -hd, 0, hw, hd, h);
  } else if (cls == "counter") {
    mat({0.75f, 0.75f, 0.72f}, Texture::kWood, 0.3f);
    box(-hw, -hd, 0, hw, hd, h - 0.04);
    mat({0.35f, 0.33f, 0.32f}, Texture::kNoise, 0.05f);
    box(-hw, -hd, h - 0.04, hw, hd, h);
  } else if (cls == "shelf" || cls == "wardrobe") {
    mat(wood, Texture::kWood, 0.4f);
    box(-hw, -hd, 0, hw, hd, h);
  } else {
    throw InternalError(__FILE__, __LINE__, "no model for " + cls);
  }
}

// --- Placement -----------------------------------------------------------------------------

struct Footprint {
  Rect rect;
  double top = 0;  // height above the floor of the thing occupying it
};

struct Support {
  Rect rect;
  double z = 0;  // world height of the top surface
  std::vector<Rect> used;
};

struct WallSlot {
  int edge;
  double a, b, z0, z1;
};

struct RoomState {
  Rect interior;
  std::vector<Footprint> occupied;  // doors keep a clear zone too
  std::vector<Support> supports;
  std::vector<WallSlot> wall_items;
  int table = -1;         // index into occupied of the last table/desk
  Vector3d table_center;  // world
  Vector3d table_dims;    // width along x, depth along y after rotation
};

Vector3d EdgeNormal(int edge) {
  static const Vector3d kNormals[] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}};
  return kNormals[edge];
}

// World xy rectangle of a footprint of width w (along the wall) and depth d, against `edge`
// at position s (the start along the edge coordinate).
Rect WallRect(const Rect& in, int edge, double s, double w, double d) {
  switch (edge) {
    case 0:
      return {in.x0, s, in.x0 + d, s + w};
    case 1:
      return {in.x1 - d, s, in.x1, s + w};
    case 2:
      return {s, in.y0, s + w, in.y0 + d};
    default:
      return {s, in.y1 - d, s + w, in.y1};
  }
}

double EdgeLo(const Rect& in, int edge) { return edge < 2 ? in.y0 : in.x0; }
double EdgeHi(const Rect& in, int edge) { return edge < 2 ? in.y1 : in.x1; }

// yaw that turns the model's back (+y) towards the wall whose inward normal is n.
double YawFacing(const Vector3d& n) { return std::atan2(n.x(), -n.y()); }

bool Free(const RoomState& s, const Rect& r, double clearance, double min_top = -1) {
  if (!r.Inside(s.interior)) return false;
  for (const Footprint& f : s.occupied) {
    if (f.top > min_top && f.rect.Grow(clearance).Overlaps(r)) return false;
  }
  return true;
}

class Furnisher {
 public:
  Furnisher(Building* b, Random* r, const BuildingOptions& o) : b_(b), r_(r), o_(o) {}

  void Furnish(int room_index) {
    const RoomPlan& room = b_->rooms[room_index];
    RoomState s;
    s.interior = room.rect.Grow(-kWall);
    for (const Door& d : room.doors) {
      s.occupied.push_back({WallRect(s.interior, d.edge, d.a - 0.1, d.b - d.a + 0.2, 1.0), 10.0});
    }
    const auto& programs = Programs();
    auto it = programs.find(room.category);
    if (it == programs.end()) return;
    for (const Item& item : it->second) {
      const int n = r_->Int(item.min, item.max);
      for (int k = 0; k < n; ++k) Place(room_index, &s, item);
    }
    if (o_.mirror && room.category == "bathroom" && !mirror_done_) {
      mirror_done_ = PlaceDistractor(room_index, &s, "mirror");
    }
    if (o_.picture && room.category == "living_room" && !picture_done_) {
      picture_done_ = PlaceDistractor(room_index, &s, "picture");
    }
    states_.push_back(s);
  }

  // Rooms without the preferred host still get the distractors.
  void PlaceMissingDistractors() {
    for (size_t i = 0; i < b_->rooms.size(); ++i) {
      if (o_.mirror && !mirror_done_) mirror_done_ = PlaceDistractor(i, &states_[i], "mirror");
      if (o_.picture && !picture_done_) {
        picture_done_ = PlaceDistractor(i, &states_[i], "picture");
      }
    }
  }

  void PlaceCameras(int room_index) {
    const RoomPlan& room = b_->rooms[room_index];
    const RoomState& s = states_[room_index];
    const Rect inner = s.interior.Grow(-0.5);
    const int want = std::clamp(1 + static_cast<int>(room.rect.Area() / 10.0 + r_->Uniform()), 1,
                                o_.max_cameras_per_room);
    std::vector<Vector3d> placed;
    for (int tries = 0; tries < 400 && static_cast<int>(placed.size()) < want; ++tries) {
      const double clearance = tries < 300 ? 0.3 : 0.05;
      const double x = r_->Uniform(inner.x0, inner.x1), y = r_->Uniform(inner.y0, inner.y1);
      const Rect spot{x - 0.01, y - 0.01, x + 0.01, y + 0.01};
      bool ok = true;
      for (size_t k = room.doors.size(); k < s.occupied.size(); ++k) {
        if (s.occupied[k].rect.Grow(clearance).Overlaps(spot)) ok = false;
      }
      for (const Vector3d& q : placed) {
        if (std::hypot(q.x() - x, q.y() - y) < 1.0) ok = false;
      }
      if (!ok) continue;
      const Vector3d pos(x, y, room.z0 + r_->Uniform(1.4, 1.6));
      placed.push_back(pos);
      b_->cameras.push_back({room_index, LevelPose(pos, r_->Uniform(0, 2 * M_PI))});
    }
  }

 private:
  void BeginObject(int room_index, const std::string& cls) {
    FaceTag tag;
    tag.room = static_cast<uint32_t>(room_index + 1);
    if (IsBackground(cls)) {
      tag.kind = SurfaceKind::kFurniture;
    } else {
      b_->objects.push_back({CocoClass(cls), room_index});
      tag.object = static_cast<uint32_t>(b_->objects.size());
      tag.kind = SurfaceKind::kObject;
    }
    b_->builder.SetTag(tag);
    b_->builder.SetMaxEdge(IsBackground(cls) ? o_.max_edge : std::min(o_.max_edge, 0.1));
  }

  void Place(int room_index, RoomState* s, const Item& item) {
    const std::string cls = item.cls;
    const RoomPlan& room = b_->rooms[room_index];
    const Vector3d d = SampleDims(cls, r_);
    for (int attempt = 0; attempt < 60; ++attempt) {
      Placement p;
      Rect fp;
      double base = room.z0;
      Support* support = nullptr;
      switch (item.where) {
        case Where::kWall:
        case Where::kWallHigh: {
          const int edge = r_->Int(0, 3);
          const double lo = EdgeLo(s->interior, edge), hi = EdgeHi(s->interior, edge);
          if (hi - lo < d.x() + 0.1) continue;
          const double start = r_->Uniform(lo + 0.05, hi - 0.05 - d.x());
          fp = WallRect(s->interior, edge, start, d.x(), d.y());
          const Vector3d n = EdgeNormal(edge);
          p.yaw = YawFacing(n);
          if (item.where == Where::kWall) {
            if (!Free(*s, fp, 0.05)) continue;
          } else {
            const double z0 = cls == "clock" ? 2.0 - d.z() / 2 : r_->Uniform(0.9, 1.1);
            if (!Free(*s, fp, 0.05, z0 - 0.05) ||
                !WallFree(*s, edge, start, d.x(), z0, z0 + d.z())) {
              continue;
            }
            s->wall_items.push_back({edge, start, start + d.x(), z0, z0 + d.z()});
            base += z0;
          }
          break;
        }
        case Where::kCenter:
        case Where::kAround: {
          if (item.where == Where::kAround && s->table < 0) {
            Place(room_index, s, {item.cls, 1, 1, Where::kWall});
            return;
          }
          if (item.where == Where::kCenter) {
            const bool turn = r_->Chance(0.5);
            const double fw = turn ? d.y() : d.x(), fd = turn ? d.x() : d.y();
            const Rect inner = s->interior.Grow(-0.8);
            if (inner.Width() < fw || inner.Depth() < fd) return;
            const double x = r_->Uniform(inner.x0 + fw / 2, inner.x1 - fw / 2);
            const double y = r_->Uniform(inner.y0 + fd / 2, inner.y1 - fd / 2);
            fp = {x - fw / 2, y - fd / 2, x + fw / 2, y + fd / 2};
            if (!Free(*s, fp, 0.6)) continue;
            p.yaw = turn ? M_PI / 2 : 0.0;
          } else {
            // A chair on a random side of the table, pulled out a little, facing it.
            static const Vector3d kOut[] = {{-1, 0, 0}, {1, 0, 0}, {0, -1, 0}, {0, 1, 0}};
            const Vector3d n = kOut[r_->Int(0, 3)];  // from the table's centre to the chair
            const bool across_x = n.x() != 0;
            const Vector3d tangent = across_x ? Vector3d(0, 1, 0) : Vector3d(1, 0, 0);
            const Vector3d& td = s->table_dims;
            const double half = across_x ? td.x() / 2 : td.y() / 2;
            const double room_along = (across_x ? td.y() : td.x()) - d.x() - 0.1;
            const double off = r_->Uniform(-0.5, 0.5) * std::max(0.0, room_along);
            const Vector3d pos = s->table_center + n * (half + d.y() / 2 - 0.05) + tangent * off;
            p.yaw = std::atan2(-n.x(), n.y());  // the chair's front (local −y) faces the table
            const double fw = across_x ? d.y() : d.x(), fd = across_x ? d.x() : d.y();
            fp = {pos.x() - fw / 2, pos.y() - fd / 2, pos.x() + fw / 2, pos.y() + fd / 2};
            // The chair may tuck under its own table, not into anything else.
            Footprint table = s->occupied[s->table];
            s->occupied[s->table].top = -2;
            const bool free = Free(*s, fp, 0.05);
            s->occupied[s->table] = table;
            if (!free) continue;
          }
          break;
        }
        case Where::kOn: {
          if (s->supports.empty()) return;
          support = &s->supports[r_->Int(0, static_cast<int>(s->supports.size()) - 1)];
          const Rect in = support->rect.Grow(-0.03);
          const bool turn = r_->Chance(0.5);
          const double fw = turn ? d.y() : d.x(), fd = turn ? d.x() : d.y();
          if (in.Width() < fw || in.Depth() < fd) continue;
          const double x = r_->Uniform(in.x0 + fw / 2, in.x1 - fw / 2);
          const double y = r_->Uniform(in.y0 + fd / 2, in.y1 - fd / 2);
          fp = {x - fw / 2, y - fd / 2, x + fw / 2, y + fd / 2};
          bool ok = true;
          for (const Rect& u : support->used) ok = ok && !u.Grow(0.02).Overlaps(fp);
          if (!ok) continue;
          p.yaw = (turn ? M_PI / 2 : 0.0) + (r_->Chance(0.5) ? M_PI : 0.0);
          base = support->z + 0.002;  // just above, so that the surfaces do not coincide
          break;
        }
      }
      p.translation = Vector3d(0.5 * (fp.x0 + fp.x1), 0.5 * (fp.y0 + fp.y1), base);
      BeginObject(room_index, cls);
      BuildModel(&b_->builder, cls, d, p, r_);
      if (support) {
        support->used.push_back(fp);
      } else {
        // A wall-mounted item blocks the floor below it up to its top.
        s->occupied.push_back({fp, base - room.z0 + d.z()});
        const double top = SupportHeight(cls, d);
        if (top > 0 && item.where != Where::kWallHigh) {
          // The bed's pillows take its head end.
          Rect r = fp;
          if (cls == "bed") r = fp.Grow(-0.25);
          s->supports.push_back({r, room.z0 + top, {}});
        }
        if (cls == "dining table" || cls == "desk") {
          s->table = static_cast<int>(s->occupied.size()) - 1;
          s->table_center = p.translation;
          s->table_dims = Vector3d(fp.Width(), fp.Depth(), d.z());
        }
      }
      return;
    }
  }

  bool WallFree(const RoomState& s, int edge, double a, double w, double z0, double z1) const {
    for (const WallSlot& slot : s.wall_items) {
      if (slot.edge == edge && a < slot.b + 0.1 && slot.a < a + w + 0.1 && z0 < slot.z1 &&
          slot.z0 < z1) {
        return false;
      }
    }
    return true;
  }

  bool PlaceDistractor(size_t room_index, RoomState* s, const std::string& kind) {
    const RoomPlan& room = b_->rooms[room_index];
    const bool mirror = kind == "mirror";
    const double w = mirror ? 0.6 : 0.8, h = mirror ? 0.8 : 0.6, z0 = mirror ? 1.2 : 1.35;
    for (int attempt = 0; attempt < 80; ++attempt) {
      const int edge = r_->Int(0, 3);
      const double lo = EdgeLo(s->interior, edge), hi = EdgeHi(s->interior, edge);
      if (hi - lo < w + 0.2) continue;
      const double start = r_->Uniform(lo + 0.1, hi - 0.1 - w);
      const Rect fp = WallRect(s->interior, edge, start, w, 0.04);
      if (!Free(*s, fp, 0.02, z0 - 0.02) || !WallFree(*s, edge, start, w, z0, z0 + h)) continue;
      s->wall_items.push_back({edge, start, start + w, z0, z0 + h});
      Placement p;
      p.yaw = YawFacing(EdgeNormal(edge));
      p.translation = Vector3d(0.5 * (fp.x0 + fp.x1), 0.5 * (fp.y0 + fp.y1), room.z0 + z0);
      FaceTag tag;
      tag.room = static_cast<uint32_t>(room_index + 1);
      tag.kind = SurfaceKind::kFurniture;
      tag.material = b_->builder.AddMaterial({Vector3f(0.25f, 0.18f, 0.1f), Texture::kWood, 0.1f});
      b_->builder.SetTag(tag);
      b_->builder.SetMaxEdge(0.1);
      b_->builder.AddBox({-w / 2 - 0.04, 0.0, -0.04}, {w / 2 + 0.04, 0.02, h + 0.04}, p);
      // The reflective or painted surface, a hair in front of the frame's face (local −y).
      Distractor dist;
      dist.kind = kind;
      dist.looks_like = mirror ? "" : "potted plant";
      dist.room = static_cast<int>(room_index);
      const double y = -0.002;
      dist.corners[0] = p.Apply({-w / 2, y, 0});
      dist.corners[1] = p.Apply({w / 2, y, 0});
      dist.corners[2] = p.Apply({w / 2, y, h});
      dist.corners[3] = p.Apply({-w / 2, y, h});
      Material m;
      m.rgb = mirror ? Vector3f(0.85f, 0.88f, 0.9f) : Vector3f(0.9f, 0.88f, 0.8f);
      m.texture = mirror ? Texture::kPlain : Texture::kPicture;
      m.picture_origin = dist.corners[0];
      m.picture_u = dist.corners[1] - dist.corners[0];
      m.picture_v = dist.corners[3] - dist.corners[0];
      tag.material = b_->builder.AddMaterial(m);
      tag.kind = mirror ? SurfaceKind::kMirror : SurfaceKind::kPicture;
      b_->builder.SetTag(tag);
      // Quad facing into the room: a × b must point along the edge's inward normal.
      b_->builder.AddQuad(dist.corners[0], dist.corners[1] - dist.corners[0],
                          dist.corners[3] - dist.corners[0]);
      b_->distractors.push_back(dist);
      return true;
    }
    return false;
  }

  Building* b_;
  Random* r_;
  const BuildingOptions& o_;
  std::vector<RoomState> states_;
  bool mirror_done_ = false, picture_done_ = false;
};

// --- Structure -----------------------------------------------------------------------------

void BuildStructure(Building* b, int room_index, double ceiling_height, Random* r) {
  const RoomPlan& room = b->rooms[room_index];
  Builder& bld = b->builder;
  bld.SetMaxEdge(0.25);
  FaceTag tag;
  tag.room = static_cast<uint32_t>(room_index + 1);
  tag.kind = SurfaceKind::kStructure;
  const Rect& o = room.rect;
  const double z0 = room.z0, zc = room.z0 + ceiling_height;
  const bool tiled = room.category == "kitchen" || room.category == "bathroom";
  tag.material =
      bld.AddMaterial(tiled ? Material{Jitter(r, {0.8f, 0.78f, 0.74f}), Texture::kTiles, 0.3f}
                            : Material{Jitter(r, {0.55f, 0.38f, 0.24f}), Texture::kWood, 0.15f});
  tag.structure = StructureClass::kFloor;
  bld.SetTag(tag);
  bld.AddQuad({o.x0, o.y0, z0}, {o.Width(), 0, 0}, {0, o.Depth(), 0});  // floor, facing up
  tag.material = bld.AddMaterial({Vector3f(0.93f, 0.93f, 0.92f), Texture::kNoise, 0.5f});
  tag.structure = StructureClass::kCeiling;
  bld.SetTag(tag);
  bld.AddQuad({o.x0, o.y0, zc}, {0, o.Depth(), 0}, {o.Width(), 0, 0});  // ceiling, facing down
  static const Vector3f kPaints[] = {{0.9f, 0.87f, 0.8f},
                                     {0.78f, 0.85f, 0.9f},
                                     {0.88f, 0.9f, 0.8f},
                                     {0.92f, 0.82f, 0.8f},
                                     {0.85f, 0.85f, 0.85f}};
  tag.material = bld.AddMaterial({Jitter(r, kPaints[r->Int(0, 4)], 0.03f), Texture::kNoise, 1.0f});
  tag.structure = StructureClass::kWall;  // the slabs, lintels and jambs included
  bld.SetTag(tag);
  for (int edge = 0; edge < 4; ++edge) {
    std::vector<Door> doors;
    for (const Door& d : room.doors) {
      if (d.edge == edge) doors.push_back(d);
    }
    std::sort(doors.begin(), doors.end(), [](const Door& a, const Door& b) { return a.a < b.a; });
    const double lo = edge < 2 ? o.y0 : o.x0, hi = edge < 2 ? o.y1 : o.x1;
    auto slab = [&](double a, double b, double za, double zb) {
      if (b - a < 1e-6) return;
      Vector3d l, h;
      switch (edge) {
        case 0:
          l = {o.x0, a, za};
          h = {o.x0 + kWall, b, zb};
          break;
        case 1:
          l = {o.x1 - kWall, a, za};
          h = {o.x1, b, zb};
          break;
        case 2:
          l = {a, o.y0, za};
          h = {b, o.y0 + kWall, zb};
          break;
        default:
          l = {a, o.y1 - kWall, za};
          h = {b, o.y1, zb};
          break;
      }
      bld.AddBox(l, h);
    };
    double at = lo;
    for (const Door& d : doors) {
      slab(at, d.a, z0, zc);
      slab(d.a, d.b, z0 + kDoorHeight, zc);  // lintel
      at = d.b;
    }
    slab(at, hi, z0, zc);
  }
}

}  // namespace

void GenerateBuilding(const BuildingOptions& o, Random* r, Building* b) {
  SG3D_CHECK(o.floors >= 1 && o.rooms_per_floor >= 1);
  const int n = o.rooms_per_floor;
  const double area = n * r->Uniform(12.0, 16.0);
  const double aspect = r->Uniform(1.2, 1.7);
  const double width = std::sqrt(area * aspect), depth = area / width;
  for (int f = 0; f < o.floors; ++f) {
    const size_t first = b->rooms.size();
    for (const Rect& rect : SplitFootprint({0, 0, width, depth}, n, r)) {
      RoomPlan room;
      room.floor = f;
      room.z0 = f * o.storey_height;
      room.rect = rect;
      b->rooms.push_back(room);
    }
    AddDoors(&b->rooms, first, r);
    AssignCategories(&b->rooms, first, f);
  }
  for (size_t i = 0; i < b->rooms.size(); ++i) {
    BuildStructure(b, static_cast<int>(i), o.ceiling_height, r);
    const Rect& rc = b->rooms[i].rect;
    b->lights.push_back(
        {0.5 * (rc.x0 + rc.x1), 0.5 * (rc.y0 + rc.y1), b->rooms[i].z0 + o.ceiling_height - 0.3});
  }
  Furnisher furnisher(b, r, o);
  for (size_t i = 0; i < b->rooms.size(); ++i) furnisher.Furnish(static_cast<int>(i));
  furnisher.PlaceMissingDistractors();
  for (size_t i = 0; i < b->rooms.size(); ++i) furnisher.PlaceCameras(static_cast<int>(i));
}

}  // namespace sg3d::synth
