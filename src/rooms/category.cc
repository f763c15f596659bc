#include "rooms/category.h"

#include <cmath>

namespace sg3d {

namespace {

// λ for the classes that characterise each category; every other class gets kFloor. The
// figures are expected counts in a typical room of the category (common sense about homes,
// not fitted to the synthetic buildings), kept coarse on purpose.
constexpr double kFloor = 0.02;
// Share of a room's objects a detector finds: without it, every small object a kitchen is
// expected to hold but the detector missed would count against the kitchen.
constexpr double kDetectionRate = 0.5;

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
// needs the steps' geometry, which this model does not look at.
double LogPrior(const std::string& c) { return c == "staircase" ? std::log(0.2) : 0.0; }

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

CategoryGuess InferSceneCategory(const RoomEvidence& e) {
  // The counts seen are the room's objects thinned by detection: Poisson(ρ λ). Then
  // log P(counts | c) = Σ_k n log(ρ λ) − ρ λ − log n!  over every class; the classes absent
  // from the room contribute −ρ λ, so ρ Σ_k λ over all 80 classes enters once per category.
  constexpr int kClasses = 80;
  std::vector<double> log_post;
  for (const std::string& c : SceneCategories()) {
    const auto& row = Table().at(c);
    double total = kFloor * (kClasses - static_cast<double>(row.size()));
    for (const auto& [k, lambda] : row) total += lambda;
    double l = LogPrior(c) + LogShape(c, e) - kDetectionRate * total;
    for (const auto& [k, n] : e.counts) {
      l += n * std::log(kDetectionRate * ExpectedCount(c, k)) - std::lgamma(n + 1);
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
