// What an object of a class can look like on the mesh, as far as the seen part of it goes: the
// documented rule (docs/MVC.md, "Which pieces become objects") that keeps a patch no object of
// that class could be out of the graph. The project stage applies it to mesh pieces, the
// centernet detector to the surface inside each box (docs/FRAMING.md).
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <string>
#include <vector>

namespace sg3d {

struct ObjectPrior {
  // The seen surface's longest extent (along its first principal axis), m. Half or less of the
  // class's smallest real size, since a part of the object may be hidden.
  double min_length_m = 0.05;
  // Whether the seen surface may be flat (thinner than kFlatThickness across its plane), and in
  // which orientation: a tv or a clock on a wall, a bed or a table seen from above.
  bool flat_vertical = false;
  bool flat_horizontal = false;
};

// A surface thinner than this across its best-fit plane (5th–95th percentile of its vertices:
// 4 mm of scan noise spreads a plane over about 1.3 cm) is flat.
constexpr double kFlatThickness = 0.04;  // m

// The prior of a COCO class; classes the table does not list get the default above.
const ObjectPrior& PriorOf(const std::string& cls);

// A seen surface's principal extents (world frame, m): length along its first axis (full
// range), thickness along its last (5th–95th percentile, robust to scan noise), and that last
// axis (the normal of a flat surface).
struct SurfaceShape {
  double length = 0, thickness = 0;
  Eigen::Vector3d normal = Eigen::Vector3d::UnitZ();
};
// Of points on the surface (mesh vertices, ray hits); zero for fewer than 3.
SurfaceShape ShapeOfPoints(const std::vector<Eigen::Vector3d>& points);

// Flat (thinner than kFlatThickness) with its normal within about 25° of the vertical.
inline bool IsHorizontal(const SurfaceShape& s) { return std::abs(s.normal.z()) > 0.9; }

// Why a surface of this shape cannot be (the seen part of) an object of class `cls`, or "" if
// it can: LengthProblem (shorter than the class's min_length_m), else FlatProblem (flat in an
// orientation the class is never flat in).
std::string LengthProblem(const std::string& cls, const SurfaceShape& shape);
std::string FlatProblem(const std::string& cls, const SurfaceShape& shape);
std::string ShapeProblem(const std::string& cls, const SurfaceShape& shape);

}  // namespace sg3d
