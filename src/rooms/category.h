// Scene category of a room from the objects it holds, its size, shape and doors, and the
// fixtures its panoramas show (docs/ROOMS.md).
#pragma once

#include <map>
#include <string>
#include <vector>

namespace sg3d {

struct RoomEvidence {
  std::map<std::string, double> counts;  // class → sum of the objects' scores
  double long_side = 0, short_side = 0;  // m, extents of the room's footprint
  double area = 0;                       // m², its free floor; 0: unknown (no area term)
  int doors = -1;                        // rooms its free space opens into; −1: unknown
  // Classes the panoramas taken in the room show more often than its objects hold (fixtures
  // on an unfurnished mesh, things the mesh missed): class → extra count, each weighing half
  // an object (a panorama also sees through doors).
  std::map<std::string, double> fixtures;
  // Share of a room's expected objects the building's graph holds (detector and furnishing
  // together), from the whole building: 0.5 for a furnished, well detected home, down to 0.02
  // for an unfurnished one, where a room's missing objects say nothing about its category.
  double detection_rate = 0.5;
};

struct CategoryGuess {
  std::string category;   // one of the 19 scene categories (docs/CONVENTIONS.md)
  double confidence = 0;  // posterior probability of `category` under the model
};

// Poisson naive Bayes: a room of category c holds Poisson(ρ λ_c,k) objects of class k,
// independently (ρ the detection rate); its floor area is log-normal around the category's
// typical size, its door count Poisson; elongated rooms favour corridors; uniform prior
// otherwise. Returns the category of highest posterior, whose probability is the confidence:
// low where the evidence is thin.
CategoryGuess InferSceneCategory(const RoomEvidence& evidence);

// The detection rate of a building whose graph holds `objects` (score sum) over `rooms` rooms.
double BuildingDetectionRate(double objects, size_t rooms);
// The model's expected count λ_c,k of class k in a room of category c.
double ExpectedCount(const std::string& category, const std::string& cls);

const std::vector<std::string>& SceneCategories();

}  // namespace sg3d
