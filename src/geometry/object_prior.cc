#include "geometry/object_prior.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstdio>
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

SurfaceShape ShapeOfPoints(const std::vector<Eigen::Vector3d>& pts) {
  SurfaceShape s;
  if (pts.size() < 3) return s;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const auto& p : pts) mean += p;
  mean /= static_cast<double>(pts.size());
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (const auto& p : pts) cov += (p - mean) * (p - mean).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(cov);  // ascending eigenvalues
  auto along = [&](const Eigen::Vector3d& axis) {
    std::vector<double> d;
    d.reserve(pts.size());
    for (const auto& p : pts) d.push_back((p - mean).dot(axis));
    std::sort(d.begin(), d.end());
    return d;
  };
  const std::vector<double> first = along(eig.eigenvectors().col(2));
  s.length = first.back() - first.front();
  const std::vector<double> last = along(eig.eigenvectors().col(0));
  const size_t n = last.size();
  s.thickness = last[std::min(n - 1, (95 * n) / 100)] - last[(5 * n) / 100];
  s.normal = eig.eigenvectors().col(0);
  return s;
}

std::string LengthProblem(const std::string& cls, const SurfaceShape& shape) {
  const ObjectPrior& prior = PriorOf(cls);
  if (shape.length >= prior.min_length_m) return "";
  char buf[160];
  std::snprintf(buf, sizeof buf, "%.2f m long, a %s is at least %.2f m", shape.length, cls.c_str(),
                prior.min_length_m);
  return buf;
}

std::string FlatProblem(const std::string& cls, const SurfaceShape& shape) {
  if (shape.thickness >= kFlatThickness) return "";
  const ObjectPrior& prior = PriorOf(cls);
  const bool horizontal = IsHorizontal(shape), vertical = std::abs(shape.normal.z()) < 0.3;
  if ((horizontal && prior.flat_horizontal) || (vertical && prior.flat_vertical)) return "";
  char buf[160];
  std::snprintf(buf, sizeof buf, "flat (%.3f m thick, %s), a %s is not", shape.thickness,
                horizontal ? "horizontal"
                : vertical ? "vertical"
                           : "slanted",
                cls.c_str());
  return buf;
}

std::string ShapeProblem(const std::string& cls, const SurfaceShape& shape) {
  std::string why = LengthProblem(cls, shape);
  return why.empty() ? FlatProblem(cls, shape) : why;
}

}  // namespace sg3d
