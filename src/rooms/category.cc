#include "rooms/category.h"

#include <algorithm>
#include <cmath>

namespace sg3d {

namespace {

// λ for the classes that characterise each category; every other class gets kFloor. The
// figures are expected counts in a typical room of the category (common sense about homes,
// not fitted to the synthetic buildings), kept coarse on purpose.
constexpr double kFloor = 0.02;
// Share of a room's objects a detector finds (RoomEvidence::detection_rate, at most this):
// without it, every small object a kitchen is expected to hold but the detector missed would
// count against the kitchen.
constexpr double kDetectionRate = 0.5;
constexpr double kMinDetectionRate = 0.02;
constexpr double kTypicalObjects = 5;  // a furnished room's objects, as a detector finds them
constexpr double kFixtureWeight = 0.5;

// Typical floor area (m², the median of a log-normal) with its spread in log units, and the
// expected number of rooms a room of the category opens into: common sense about homes (a
// closet 2 m² behind one door, a corridor 7 m² with 3–4), not fitted to any data.
struct Geometry {
  double area, log_sigma, doors;
};
const std::map<std::string, Geometry>& GeometryTable() {
  static const std::map<std::string, Geometry> table = {
      {"bathroom", {5, 0.45, 1.1}},     {"bedroom", {13, 0.35, 1.3}},
      {"childs_room", {11, 0.35, 1.2}}, {"closet", {2, 0.6, 1.0}},
      {"corridor", {7, 0.6, 3.5}},      {"dining_room", {14, 0.35, 2.0}},
      {"empty_room", {12, 0.8, 1.5}},   {"exercise_room", {18, 0.5, 1.2}},
      {"garage", {30, 0.4, 1.2}},       {"home_office", {10, 0.4, 1.2}},
      {"kitchen", {12, 0.4, 2.0}},      {"living_room", {24, 0.4, 2.5}},
      {"lobby", {8, 0.6, 3.0}},         {"pantry_room", {2.5, 0.6, 1.0}},
      {"playroom", {15, 0.4, 1.3}},     {"staircase", {6, 0.5, 2.0}},
      {"storage_room", {4, 0.6, 1.0}},  {"television_room", {18, 0.4, 1.5}},
      {"utility_room", {5, 0.5, 1.2}}};
  return table;
}

const std::map<std::string, std::map<std::string, double>>& Table() {
  static const std::map<std::string, std::map<std::string, double>> table = {
      {"bathroom",
       {{"toilet", 1.0},
        {"sink", 1.0},
        {"toothbrush", 0.5},
        {"bottle", 0.5},
        {"cup", 0.2},
        {"hair drier", 0.2}}},
      {"bedroom",
       {{"bed", 1.0},
        {"chair", 0.4},
        {"tv", 0.3},
        {"book", 0.8},
        {"clock", 0.4},
        {"potted plant", 0.3},
        {"laptop", 0.2},
        {"vase", 0.2},
        {"suitcase", 0.2},
        {"teddy bear", 0.1},
        {"couch", 0.1}}},
      {"childs_room",
       {{"bed", 0.8},
        {"teddy bear", 1.0},
        {"book", 1.0},
        {"sports ball", 0.5},
        {"chair", 0.5},
        {"kite", 0.1}}},
      {"closet",
       {{"suitcase", 0.5}, {"handbag", 0.5}, {"backpack", 0.3}, {"tie", 0.3}, {"umbrella", 0.3}}},
      {"corridor", {{"potted plant", 0.3}, {"clock", 0.2}, {"umbrella", 0.1}, {"bench", 0.1}}},
      {"dining_room",
       {{"dining table", 1.0},
        {"chair", 4.0},
        {"vase", 0.5},
        {"bowl", 0.5},
        {"cup", 0.6},
        {"wine glass", 0.6},
        {"bottle", 0.5},
        {"potted plant", 0.4},
        {"clock", 0.3}}},
      {"empty_room", {}},
      {"exercise_room",
       {{"sports ball", 0.5}, {"bench", 0.5}, {"bicycle", 0.3}, {"tv", 0.3}, {"bottle", 0.3}}},
      {"garage",
       {{"car", 0.8},
        {"bicycle", 0.7},
        {"motorcycle", 0.3},
        {"bottle", 0.2},
        {"sports ball", 0.2}}},
      {"home_office",
       {{"laptop", 1.0},
        {"keyboard", 0.6},
        {"mouse", 0.6},
        {"chair", 1.2},
        {"book", 1.5},
        {"tv", 0.4},
        {"cell phone", 0.3},
        {"potted plant", 0.3},
        {"clock", 0.3},
        {"cup", 0.3},
        {"dining table", 0.8}}},  // COCO has no desk: detectors call desks dining tables
      {"kitchen",
       {{"refrigerator", 1.0},
        {"oven", 1.0},
        {"sink", 1.0},
        {"microwave", 0.8},
        {"toaster", 0.5},
        {"bottle", 1.0},
        {"bowl", 1.0},
        {"cup", 1.0},
        {"knife", 0.4},
        {"spoon", 0.3},
        {"chair", 1.5},
        {"dining table", 0.4},
        {"potted plant", 0.3},
        {"clock", 0.3},
        {"wine glass", 0.3},
        {"banana", 0.2},
        {"apple", 0.2},
        {"orange", 0.2}}},
      {"living_room",
       {{"couch", 1.2},
        {"tv", 0.9},
        {"chair", 1.0},
        {"potted plant", 0.8},
        {"book", 0.8},
        {"vase", 0.5},
        {"clock", 0.4},
        {"remote", 0.4},
        {"dining table", 0.2},
        {"cup", 0.2},
        {"teddy bear", 0.1}}},
      {"lobby",
       {{"chair", 1.0}, {"couch", 0.5}, {"potted plant", 1.0}, {"bench", 0.3}, {"clock", 0.3}}},
      {"pantry_room",
       {{"bottle", 1.5},
        {"bowl", 0.5},
        {"refrigerator", 0.3},
        {"banana", 0.3},
        {"apple", 0.3},
        {"orange", 0.3}}},
      {"playroom",
       {{"teddy bear", 1.0},
        {"sports ball", 0.8},
        {"kite", 0.2},
        {"book", 0.6},
        {"chair", 0.6},
        {"couch", 0.2},
        {"tv", 0.3}}},
      {"staircase", {{"potted plant", 0.2}}},
      {"storage_room",
       {{"suitcase", 0.5}, {"bottle", 0.3}, {"chair", 0.3}, {"bicycle", 0.2}, {"book", 0.5}}},
      {"television_room",
       {{"tv", 1.0}, {"couch", 1.2}, {"chair", 0.6}, {"remote", 0.6}, {"potted plant", 0.3}}},
      {"utility_room", {{"sink", 0.6}, {"bottle", 0.5}, {"refrigerator", 0.2}}},
  };
  return table;
}

// Categories that objects alone cannot tell from an empty room get a lower prior: a staircase
// needs the steps' geometry, which this model does not look at. A child's room is a bedroom
// furnished for a child: without the toys that tell it apart, a bed says bedroom.
double LogPrior(const std::string& c) {
  if (c == "staircase") return std::log(0.2);
  if (c == "childs_room") return std::log(0.5);
  return 0.0;
}

// Elongation: corridors are long and narrow.
double LogShape(const std::string& c, const RoomEvidence& e) {
  if (c != "corridor" || e.short_side <= 0) return 0.0;
  const bool elongated = e.long_side / e.short_side >= 2.5 && e.short_side <= 2.8;
  return elongated ? std::log(6.0) : std::log(0.1);
}

}  // namespace

const std::vector<std::string>& SceneCategories() {
  static const std::vector<std::string> names = [] {
    std::vector<std::string> v;
    for (const auto& [c, row] : Table()) v.push_back(c);
    return v;
  }();
  return names;
}

double ExpectedCount(const std::string& category, const std::string& cls) {
  const auto& row = Table().at(category);
  auto it = row.find(cls);
  return it == row.end() ? kFloor : it->second;
}

double BuildingDetectionRate(double objects, size_t rooms) {
  if (rooms == 0) return kDetectionRate;
  return std::clamp(objects / (kTypicalObjects * static_cast<double>(rooms)), kMinDetectionRate,
                    kDetectionRate);
}

CategoryGuess InferSceneCategory(const RoomEvidence& e) {
  // The counts seen are the room's objects thinned by detection: Poisson(ρ λ). Then
  // log P(counts | c) = Σ_k n log(ρ λ) − ρ λ − log n!  over every class; the classes absent
  // from the room contribute −ρ λ, so ρ Σ_k λ over all 80 classes enters once per category.
  constexpr int kClasses = 80;
  const double rho = std::clamp(e.detection_rate, kMinDetectionRate, kDetectionRate);
  // Size, doors and what the panoramas show speak where the graph's objects cannot: their
  // weight falls from 1 in an unfurnished building to 0 in a furnished, well detected one,
  // where the objects decide as in the paper (panoramas also see the next room through its
  // door, and synthetic rooms, sized by a floor-plan split, keep their categories).
  const double w = 1.0 - (rho - kMinDetectionRate) / (kDetectionRate - kMinDetectionRate);
  std::map<std::string, double> seen = e.counts;
  for (const auto& [k, n] : e.fixtures) seen[k] += w * kFixtureWeight * n;
  std::vector<double> log_post;
  for (const std::string& c : SceneCategories()) {
    const auto& row = Table().at(c);
    double total = kFloor * (kClasses - static_cast<double>(row.size()));
    for (const auto& [k, lambda] : row) total += lambda;
    double l = LogPrior(c) + LogShape(c, e) - rho * total;
    for (const auto& [k, n] : seen) {
      l += n * std::log(rho * ExpectedCount(c, k)) - std::lgamma(n + 1);
    }
    const Geometry& g = GeometryTable().at(c);
    if (e.area > 0) {
      const double z = (std::log(e.area) - std::log(g.area)) / g.log_sigma;
      l += w * (-0.5 * z * z - std::log(g.log_sigma));
    }
    if (e.doors >= 0) {
      l += w * (e.doors * std::log(g.doors) - g.doors - std::lgamma(e.doors + 1.0));
    }
    log_post.push_back(l);
  }
  size_t best = 0;
  for (size_t i = 1; i < log_post.size(); ++i) {
    if (log_post[i] > log_post[best]) best = i;
  }
  double z = 0;
  for (double l : log_post) z += std::exp(l - log_post[best]);
  return {SceneCategories()[best], 1.0 / z};
}

}  // namespace sg3d
