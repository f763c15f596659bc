#include "export/graph_json.h"

#include <nlohmann/json.hpp>

#include "db/database.h"
#include "sql/export_sql.h"
#include "util/error.h"
#include "util/file_whole.h"

namespace sg3d {

namespace {

using Json = nlohmann::ordered_json;

// The row's non-NULL, non-blob columns by name, but those in `skip`.
Json Attributes(const db::Statement& s, std::initializer_list<const char*> skip = {}) {
  Json a = Json::object();
  for (int c = 0; c < s.ColumnCount(); ++c) {
    const std::string name = s.ColumnName(c);
    if (std::find_if(skip.begin(), skip.end(), [&](const char* k) { return name == k; }) !=
        skip.end()) {
      continue;
    }
    switch (s.ColumnType(c)) {
      case 1:
        a[name] = s.Int(c);
        break;
      case 2:
        a[name] = s.Double(c);
        break;
      case 3:
        a[name] = s.Text(c);
        break;
      default:
        break;  // NULL and blobs stay out
    }
  }
  return a;
}

std::string Node(const char* layer, int64_t id) { return std::string(layer) + ":" + std::to_string(id); }

}  // namespace

GraphJsonResult WriteNodeLinkGraph(const std::string& db_path, const std::string& out_path) {
  auto db = db::Database::Open(db_path, db::Database::Mode::kReadOnly);
  Json nodes = Json::array(), links = Json::array();
  auto parent = [&](const std::string& from, const std::string& to) {
    links.push_back({{"source", from}, {"target", to}, {"kind", "parent"}});
  };
  // Layer by layer, each node's parent: the nearest layer above that it names.
  struct Layer {
    const char* name;
    std::string_view sql;
  };
  const Layer layers[] = {{"building", sql::kGraphBuildings}, {"floor", sql::kGraphFloors},
                          {"room", sql::kGraphRooms},         {"object", sql::kGraphObjects},
                          {"camera", sql::kGraphCameras}};
  for (const Layer& l : layers) {
    db::Statement s = db->Prepare(l.sql);
    while (s.Step()) {
      Json n = Attributes(s);
      const int64_t id = n["id"].get<int64_t>();
      const std::string node = Node(l.name, id);
      n["id"] = node;
      n["layer"] = l.name;
      n["sg3d_id"] = id;
      if (n.contains("room_id")) {
        parent(Node("room", n["room_id"].get<int64_t>()), node);
      } else if (n.contains("floor_id")) {
        parent(Node("floor", n["floor_id"].get<int64_t>()), node);
      } else if (n.contains("building_id")) {
        parent(Node("building", n["building_id"].get<int64_t>()), node);
      }
      nodes.push_back(std::move(n));
    }
  }
  const struct {
    const char *kind, *layer, *a, *b;
    std::string_view sql;
  } pairs[] = {{"object_pair", "object", "object_a", "object_b", sql::kGraphObjectPairs},
               {"room_pair", "room", "room_a", "room_b", sql::kGraphRoomPairs}};
  for (const auto& p : pairs) {
    db::Statement s = db->Prepare(p.sql);
    while (s.Step()) {
      Json link = {{"source", Node(p.layer, s.Int(0))}, {"target", Node(p.layer, s.Int(1))},
                   {"kind", p.kind}};
      link.update(Attributes(s, {p.a, p.b}));
      links.push_back(std::move(link));
    }
  }
  if (nodes.empty()) Fail(db_path, ": holds no building (run `sg3d ingest` first)");
  GraphJsonResult r{nodes.size(), links.size()};
  const Json graph = {{"directed", true},
                      {"multigraph", false},
                      {"graph", {{"source", db_path}, {"schema", db->SchemaVersion()}}},
                      {"nodes", std::move(nodes)},
                      {"links", std::move(links)}};
  WriteFileWhole(out_path, graph.dump() + "\n");
  return r;
}

}  // namespace sg3d
