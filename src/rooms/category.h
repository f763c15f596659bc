// Scene category of a room from the objects it holds (docs/ROOMS.md).
#pragma once

#include <map>
#include <string>
#include <vector>

namespace sg3d {

struct RoomEvidence {
  std::map<std::string, double> counts;  // class → sum of the objects' scores
  double long_side = 0, short_side = 0;  // m, extents of the room's footprint
};

struct CategoryGuess {
  std::string category;   // one of the 19 scene categories (docs/CONVENTIONS.md)
  double confidence = 0;  // posterior probability of `category` under the model
};

// Poisson naive Bayes: a room of category c holds Poisson(λ_c,k) objects of class k,
// independently; elongated rooms favour corridors; uniform prior otherwise. Returns the
// category of highest posterior.
CategoryGuess InferSceneCategory(const RoomEvidence& evidence);

// The model's expected count λ_c,k of class k in a room of category c.
double ExpectedCount(const std::string& category, const std::string& cls);

const std::vector<std::string>& SceneCategories();

}  // namespace sg3d
