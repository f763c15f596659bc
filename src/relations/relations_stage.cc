#include "relations/relations_stage.h"

#include <tbb/parallel_for.h>

#include <cmath>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>

#include "attributes/shape.h"
#include "db/mesh_store.h"
#include "db/readers.h"
#include "sql/relations_sql.h"
#include "util/error.h"
#include "util/limits.h"
#include "util/json_fields.h"

namespace sg3d {

void RelationsOptions::Check() const {
  auto in = [](const char* name, double v, double lo, double hi) {
    if (!(v >= lo && v <= hi)) Fail("relations: ", name, " = ", v, ", expected ", lo, "..", hi);
  };
  in("support_tolerance", support_tolerance, 0, 1);
  in("support_overlap", support_overlap, 0, 1);
  in("containment_tolerance", containment_tolerance, 0, 1);
}

std::string RelationsOptions::ToJson() const {
  return nlohmann::json{{"surface_distance", surface_distance},
                        {"support_tolerance", support_tolerance},
                        {"support_overlap", support_overlap},
                        {"containment_tolerance", containment_tolerance}}
      .dump();
}

RelationsOptions RelationsOptions::FromJson(const std::string& text) {
  RelationsOptions o;
  auto j = json_fields::OptionsJson("relations options", text);
  j.Get("surface_distance", &o.surface_distance);
  j.Get("support_tolerance", &o.support_tolerance);
  j.Get("support_overlap", &o.support_overlap);
  j.Get("containment_tolerance", &o.containment_tolerance);
  return o;
}

namespace {

// volume, size x, y, z, floor area
struct Magnitudes {
  std::optional<double> v[5];
};

Magnitudes Read(db::Statement& s, int first) {
  Magnitudes m;
  for (int k = 0; k < 5; ++k) m.v[k] = s.OptDouble(first + k);
  return m;
}

// a / b, NULL where either is unknown or b is not positive.
std::optional<double> Ratio(const std::optional<double>& a, const std::optional<double>& b) {
  if (!a || !b || !(*b > 0)) return std::nullopt;
  return *a / *b;
}

// Dense pair tables grow as n²: refuse past the limit before writing any row.
void CheckPairs(size_t n, const char* nodes, const char* table) {
  const int64_t pairs = static_cast<int64_t>(n) * (static_cast<int64_t>(n) - 1) / 2;
  if (pairs > limits::kMaxPairs) {
    Fail("relations: ", n, " ", nodes, " make ", pairs, " ", table, " rows, over the limit of ",
         limits::kMaxPairs, " (docs/LIMITS.md)");
  }
}

// A face as support and containment read it: its centroid's height, its plan box, whether it
// lies flat (|n_z| > 0.9, either winding: scanned meshes do not keep one).
struct FlatFace {
  double z, x0, x1, y0, y1;
  bool flat;
};

struct Piece {
  Eigen::AlignedBox3d box;  // empty without faces
  std::vector<FlatFace> faces;
};

Piece MakePiece(const Mesh& mesh, const std::vector<uint32_t>& faces,
                const Eigen::AlignedBox3d& box) {
  Piece p{box, {}};
  p.faces.reserve(faces.size());
  for (uint32_t f : faces) {
    Eigen::AlignedBox3d b;
    for (int k = 0; k < 3; ++k) b.extend(mesh.FaceVertex(f, k));
    p.faces.push_back({mesh.FaceCentroid(f).z(), b.min().x(), b.max().x(), b.min().y(),
                       b.max().y(), std::abs(mesh.FaceNormal(f).z()) > 0.9});
  }
  return p;
}

// Plan area of `f`'s box over the footprint of `box`, m².
double OverFootprint(const FlatFace& f, const Eigen::AlignedBox3d& box) {
  const double ox = std::min(f.x1, box.max().x()) - std::max(f.x0, box.min().x());
  const double oy = std::min(f.y1, box.max().y()) - std::max(f.y0, box.min().y());
  return ox > 0 && oy > 0 ? ox * oy : 0;
}

double Footprint(const Eigen::AlignedBox3d& b) {
  return (b.max().x() - b.min().x()) * (b.max().y() - b.min().y());
}

bool PlanOverlap(const Eigen::AlignedBox3d& a, const Eigen::AlignedBox3d& b) {
  return a.min().x() < b.max().x() && b.min().x() < a.max().x() && a.min().y() < b.max().y() &&
         b.min().y() < a.max().y();
}

// Does `up` rest on `down`: flat faces of `down` within the tolerance of up's bottom, and above
// down's own bottom, cover at least `support_overlap` of up's footprint (a cup on a table top,
// a book on a bed's mattress below its headboard; not a bottle beside a bowl on the counter,
// whose flat faces there are the bowl's bottom). The gap (up's bottom minus those faces' mean
// height, m) when it does.
std::optional<double> RestsOn(const Piece& up, const Piece& down, const RelationsOptions& o) {
  const double bottom = up.box.min().z(), tol = o.support_tolerance;
  if (bottom <= down.box.min().z() + tol || bottom > down.box.max().z() + tol ||
      up.box.max().z() <= bottom + tol || !PlanOverlap(up.box, down.box)) {
    return std::nullopt;
  }
  const double footprint = Footprint(up.box);
  double covered = 0, height = 0;
  for (const FlatFace& f : down.faces) {
    if (!f.flat || std::abs(f.z - bottom) > tol) continue;
    const double a = OverFootprint(f, up.box);
    covered += a, height += a * f.z;
  }
  if (covered <= 0 || covered < o.support_overlap * footprint) return std::nullopt;
  return bottom - height / covered;
}

// Is `in` inside `out`: its box within out's grown by the tolerance, smaller, and faces of
// `out` above it cover at least `support_overlap` of its footprint (a bowl in a microwave, a
// book on a shelf of a bookcase; not a book lying on a bed, which nothing of the bed covers).
bool Inside(const Piece& in, const Piece& out, const RelationsOptions& o) {
  const Eigen::Vector3d t = Eigen::Vector3d::Constant(o.containment_tolerance);
  if (!(in.box.min().array() >= (out.box.min() - t).array()).all() ||
      !(in.box.max().array() <= (out.box.max() + t).array()).all() ||
      !(in.box.volume() < out.box.volume())) {
    return false;
  }
  double covered = 0;
  for (const FlatFace& f : out.faces) {
    if (f.z >= in.box.max().z() - o.containment_tolerance) covered += OverFootprint(f, in.box);
  }
  return covered > 0 && covered >= o.support_overlap * Footprint(in.box);
}

// Support and containment of a pair, as the object_pair columns hold them.
struct Contact {
  std::optional<std::string> support, containment;
  std::optional<double> gap;
};

Contact Touch(const Piece& a, const Piece& b, const RelationsOptions& o) {
  Contact c;
  if (a.box.isEmpty() || b.box.isEmpty()) return c;
  const auto ab = RestsOn(a, b, o), ba = RestsOn(b, a, o);
  if (ab && (!ba || std::abs(*ab) <= std::abs(*ba))) {
    c.support = "a_on_b", c.gap = ab;
  } else if (ba) {
    c.support = "b_on_a", c.gap = ba;
  }
  if (Inside(a, b, o)) {
    c.containment = "a_in_b";
  } else if (Inside(b, a, o)) {
    c.containment = "b_in_a";
  }
  return c;
}

// Boxes of each node's faces, by id (nodes without faces get none).
std::map<int64_t, Eigen::AlignedBox3d> Boxes(const Mesh& mesh,
                                              const std::map<int64_t, std::vector<uint32_t>>& sets) {
  std::map<int64_t, Eigen::AlignedBox3d> out;
  for (const auto& [id, faces] : sets) {
    std::vector<uint32_t> valid;
    for (uint32_t f : faces) {
      if (f < mesh.NumFaces()) valid.push_back(f);
    }
    const Eigen::AlignedBox3d box = mesh.FaceSetExtent(valid).box;
    if (!box.isEmpty()) out[id] = box;
  }
  return out;
}

void WriteBoxes(db::Database& db, std::string_view insert,
                const std::map<int64_t, Eigen::AlignedBox3d>& boxes) {
  db::Statement s = db.Prepare(insert);
  for (const auto& [id, b] : boxes) {
    s.Run(id, b.min().x(), b.max().x(), b.min().y(), b.max().y(), b.min().z(), b.max().z());
  }
}

}  // namespace

RelationsResult RunRelations(db::StageScope& scope, const RelationsOptions& options) {
  options.Check();
  db::Database& db = scope.db();
  struct Object {
    int64_t id;
    std::optional<int64_t> room;
    Magnitudes m;
    std::vector<uint32_t> faces;
    Piece piece;  // its faces for support and containment
  };
  std::vector<Object> objects;
  std::map<int64_t, size_t> index;
  {
    db::Statement s = db.Prepare(sql::kRelObjects);
    while (s.Step()) {
      index[s.Int(0)] = objects.size();
      objects.push_back({s.Int(0), s.OptInt(1), Read(s, 2), {}, {}});
    }
  }
  const size_t n = objects.size();
  CheckPairs(n, "objects", "object_pair");
  // The pieces' boxes, for support, containment and the R*Tree.
  const Mesh mesh = db::ReadMesh(db);
  const auto object_faces = db::ReadObjectFaces(db);
  const auto object_boxes = Boxes(mesh, object_faces);
  const auto room_boxes = Boxes(mesh, db::ReadRoomFaces(db));
  for (const auto& [id, faces] : object_faces) {
    auto it = index.find(id);
    if (it == index.end()) continue;
    for (uint32_t f : faces) {
      if (f < mesh.NumFaces()) objects[it->second].faces.push_back(f);
    }
  }
  tbb::parallel_for(size_t{0}, n, [&](size_t i) {
    const auto box = object_boxes.find(objects[i].id);
    if (box != object_boxes.end()) {
      objects[i].piece = MakePiece(mesh, objects[i].faces, box->second);
    }
  });
  // Surface distances: distance[a][b - a - 1] for the pair (a, b), a < b.
  std::vector<std::vector<double>> distance;
  if (options.surface_distance && n > 1) {
    std::vector<std::unique_ptr<DistanceTree>> trees(n);
    std::vector<std::vector<Eigen::Vector3d>> vertices(n);
    tbb::parallel_for(size_t{0}, n, [&](size_t i) {
      trees[i] = std::make_unique<DistanceTree>(mesh, objects[i].faces);
      vertices[i] = FaceVertices(mesh, objects[i].faces);
    });
    distance.resize(n);
    tbb::parallel_for(size_t{0}, n, [&](size_t a) {
      distance[a].assign(n - a - 1, NAN);
      for (size_t b = a + 1; b < n; ++b) {
        if (objects[a].faces.empty() || objects[b].faces.empty()) continue;
        const double ab = trees[b]->MinDistance(vertices[a], INFINITY);
        const double ba = trees[a]->MinDistance(vertices[b], ab);
        distance[a][b - a - 1] = std::min(ab, ba);
      }
    });
  }

  RelationsResult result;
  scope.ClearOutputs();
  db::Statement pair = db.Prepare(sql::kInsertObjectPair);
  for (size_t a = 0; a < n; ++a) {
    for (size_t b = a + 1; b < n; ++b) {
      const Object& A = objects[a];
      const Object& B = objects[b];
      int64_t same_room = -1;  // rooms have positive ids
      if (A.room && B.room && *A.room == *B.room) same_room = *A.room;
      const auto same = same_room > 0 ? std::optional<int64_t>(same_room) : std::nullopt;
      std::optional<double> d;
      if (!distance.empty() && std::isfinite(distance[a][b - a - 1])) d = distance[a][b - a - 1];
      const Contact c = Touch(A.piece, B.piece, options);
      // Ids come ordered, so a < b holds for the CHECK.
      pair.Run(A.id, B.id, same, Ratio(A.m.v[0], B.m.v[0]), Ratio(A.m.v[1], B.m.v[1]),
               Ratio(A.m.v[2], B.m.v[2]), Ratio(A.m.v[3], B.m.v[3]), Ratio(A.m.v[4], B.m.v[4]), d,
               c.support, c.gap, c.containment);
      ++result.object_pairs;
      result.supports += c.support.has_value();
      result.containments += c.containment.has_value();
    }
  }
  std::vector<std::pair<int64_t, Magnitudes>> rooms;
  {
    db::Statement s = db.Prepare(sql::kRelRooms);
    while (s.Step()) rooms.emplace_back(s.Int(0), Read(s, 1));
  }
  CheckPairs(rooms.size(), "rooms", "room_pair");
  db::Statement room_pair = db.Prepare(sql::kInsertRoomPair);
  for (size_t a = 0; a < rooms.size(); ++a) {
    for (size_t b = a + 1; b < rooms.size(); ++b) {
      const Magnitudes& A = rooms[a].second;
      const Magnitudes& B = rooms[b].second;
      room_pair.Run(rooms[a].first, rooms[b].first, Ratio(A.v[0], B.v[0]), Ratio(A.v[1], B.v[1]),
                    Ratio(A.v[2], B.v[2]), Ratio(A.v[3], B.v[3]), Ratio(A.v[4], B.v[4]));
      ++result.room_pairs;
    }
  }
  WriteBoxes(db, sql::kInsertObjectBox, object_boxes);
  WriteBoxes(db, sql::kInsertRoomBox, room_boxes);
  scope.Commit(options.ToJson(), static_cast<int64_t>(result.object_pairs + result.room_pairs),
               std::to_string(result.object_pairs) + " object pairs (" +
                   std::to_string(result.supports) + " on, " +
                   std::to_string(result.containments) + " inside), " +
                   std::to_string(result.room_pairs) + " room pairs");
  return result;
}

}  // namespace sg3d
