#include "mvc/object_prior.h"

#include <map>

namespace sg3d {

const ObjectPrior& PriorOf(const std::string& cls) {
  // min length (m), may be flat on a wall, may be flat seen from above. Sizes: the small end of
  // household furniture and objects (a single bed is 0.9 m wide and 1.9 m long, a chair 0.4 m
  // wide, a toilet 0.35 m, a refrigerator at least 0.5 m), halved for occlusion and rounded.
  static const std::map<std::string, ObjectPrior> kPriors = {
      {"bed", {0.9, false, true}},
      {"couch", {0.6, false, true}},
      {"dining table", {0.5, false, true}},
      {"bench", {0.5, false, true}},
      {"chair", {0.3, false, false}},
      {"toilet", {0.3, false, false}},
      {"refrigerator", {0.5, false, false}},
      {"oven", {0.3, false, false}},
      {"sink", {0.25, false, false}},
      {"microwave", {0.2, false, false}},
      {"tv", {0.25, true, false}},
      {"laptop", {0.15, true, true}},
      {"potted plant", {0.12, false, false}},
      {"suitcase", {0.25, false, false}},
      {"teddy bear", {0.1, false, false}},
      {"toaster", {0.12, false, false}},
      {"vase", {0.08, false, false}},
      {"bottle", {0.08, false, false}},
      {"bowl", {0.06, false, false}},
      {"cup", {0.04, false, false}},
      {"clock", {0.1, true, false}},
      {"book", {0.08, true, true}},
      {"keyboard", {0.15, false, true}},
      {"cell phone", {0.05, true, true}},
      {"remote", {0.05, false, true}},
      {"mouse", {0.04, false, true}},
      {"backpack", {0.2, false, false}},
      {"handbag", {0.12, false, false}},
      {"umbrella", {0.3, false, false}},
      {"sports ball", {0.05, false, false}},
      {"scissors", {0.05, true, true}},
      {"hair drier", {0.08, false, false}},
      {"toothbrush", {0.04, false, true}},
      {"wine glass", {0.05, false, false}},
      {"fork", {0.04, false, true}},
      {"knife", {0.04, false, true}},
      {"spoon", {0.04, false, true}},
  };
  static const ObjectPrior kDefault;
  auto it = kPriors.find(cls);
  return it == kPriors.end() ? kDefault : it->second;
}

}  // namespace sg3d
