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

std::string RelationsOptions::ToJson() const {
  return nlohmann::json{{"surface_distance", surface_distance}}.dump();
}

RelationsOptions RelationsOptions::FromJson(const std::string& text) {
  RelationsOptions o;
  json_fields::OptionsJson("relations options", text).Get("surface_distance", &o.surface_distance);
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

}  // namespace

RelationsResult RunRelations(db::StageScope& scope, const RelationsOptions& options) {
  options.Check();
  db::Database& db = scope.db();
  struct Object {
    int64_t id;
    std::optional<int64_t> room;
    Magnitudes m;
    std::vector<uint32_t> faces;
  };
  std::vector<Object> objects;
  std::map<int64_t, size_t> index;
  {
    db::Statement s = db.Prepare(sql::kRelObjects);
    while (s.Step()) {
      index[s.Int(0)] = objects.size();
      objects.push_back({s.Int(0), s.OptInt(1), Read(s, 2), {}});
    }
  }
  const size_t n = objects.size();
  CheckPairs(n, "objects", "object_pair");
  // Surface distances: distance[a][b - a - 1] for the pair (a, b), a < b.
  std::vector<std::vector<double>> distance;
  if (options.surface_distance && n > 1) {
    const Mesh mesh = db::ReadMesh(db);
    for (const auto& [id, faces] : db::ReadObjectFaces(db)) {
      auto it = index.find(id);
      if (it == index.end()) continue;
      for (uint32_t f : faces) {
        if (f < mesh.NumFaces()) objects[it->second].faces.push_back(f);
      }
    }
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
      // Ids come ordered, so a < b holds for the CHECK.
      pair.Run(A.id, B.id, same, Ratio(A.m.v[0], B.m.v[0]), Ratio(A.m.v[1], B.m.v[1]),
               Ratio(A.m.v[2], B.m.v[2]), Ratio(A.m.v[3], B.m.v[3]), Ratio(A.m.v[4], B.m.v[4]), d);
      ++result.object_pairs;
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
  scope.Commit(options.ToJson(), static_cast<int64_t>(result.object_pairs + result.room_pairs),
               std::to_string(result.object_pairs) + " object pairs, " +
                   std::to_string(result.room_pairs) + " room pairs");
  return result;
}

}  // namespace sg3d
