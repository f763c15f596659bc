#include "export/graph_json.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string_view>
#include <utility>
#include <vector>

#include "db/database.h"
#include "rooms/category.h"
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

std::string Node(const char* layer, int64_t id) {
  return std::string(layer) + ":" + std::to_string(id);
}

// Every stored object and room pair: its kind, the layer's name and Spark-DSG letter, the two
// ids and the pair table's other columns.
template <typename F>
void ForEachPair(db::Database& db, F&& f) {
  const struct {
    const char *kind, *layer, *a, *b;
    char letter;
    std::string_view sql;
  } pairs[] = {{"object_pair", "object", "object_a", "object_b", 'O', sql::kGraphObjectPairs},
               {"room_pair", "room", "room_a", "room_b", 'R', sql::kGraphRoomPairs}};
  for (const auto& p : pairs) {
    db::Statement s = db.Prepare(p.sql);
    while (s.Step()) f(p.kind, p.layer, p.letter, s.Int(0), s.Int(1), Attributes(s, {p.a, p.b}));
  }
}

// Spark-DSG's node symbol: the layer's letter in the top byte, the index below.
uint64_t Symbol(char letter, int64_t id, const std::string& db_path) {
  if (id < 0 || id >= (int64_t{1} << 56)) Fail(db_path, ": id ", id, " does not fit a node symbol");
  return (uint64_t{static_cast<uint8_t>(letter)} << 56) | static_cast<uint64_t>(id);
}

Json Vec(double x, double y, double z) { return Json::array({x, y, z}); }

Json Quat(double w, double x, double y, double z) {
  return {{"w", w}, {"x", x}, {"y", y}, {"z", z}};
}

double Num(const Json& a, const char* key, double fallback = 0) {
  return a.contains(key) && a[key].is_number() ? a[key].get<double>() : fallback;
}

// An axis-aligned box from the row's `<prefix>_x/y/z` centre and size_x/y/z; INVALID without.
Json AxisBox(const Json& a, const char* centre) {
  const std::string c = centre;
  if (!a.contains(c + "_x") || !a.contains("size_x")) {
    return {{"type", "INVALID"},
            {"dimensions", Vec(0, 0, 0)},
            {"world_P_center", Vec(0, 0, 0)},
            {"world_R_center", Quat(1, 0, 0, 0)}};
  }
  return {{"type", "AABB"},
          {"dimensions", Vec(Num(a, "size_x"), Num(a, "size_y"), Num(a, "size_z"))},
          {"world_P_center",
           Vec(Num(a, (c + "_x").c_str()), Num(a, (c + "_y").c_str()), Num(a, (c + "_z").c_str()))},
          {"world_R_center", Quat(1, 0, 0, 0)}};
}

// The fields every semantic node (objects, rooms, buildings) carries in Spark-DSG 1.1.3.
Json SemanticNode(const char* type, Json metadata, const std::string& name, uint32_t label,
                  Json position, Json box, uint32_t colour_seed) {
  // A colour per label, spread around the hue circle (what Hydra's viewers colour nodes by).
  const double hue = std::fmod(colour_seed * 0.618033988749895, 1.0) * 6;
  const int sector = static_cast<int>(hue);
  const double f = hue - sector;
  const double rgb[6][3] = {{1, f, 0},     {1 - f, 1, 0}, {0, 1, f},
                            {0, 1 - f, 1}, {f, 0, 1},     {1, 0, 1 - f}};
  const auto channel = [&](int k) { return static_cast<int>(40 + 200 * rgb[sector % 6][k]); };
  return {{"type", type},
          {"position", std::move(position)},
          {"last_update_time_ns", 0},
          {"is_active", false},
          {"is_predicted", false},
          {"metadata", std::move(metadata)},
          {"name", name},
          {"color", {{"r", channel(0)}, {"g", channel(1)}, {"b", channel(2)}, {"a", 255}}},
          {"bounding_box", std::move(box)},
          {"semantic_label", label},
          {"semantic_feature", {{"rows", 0}, {"cols", 0}, {"data", nullptr}}}};
}

Json SparkEdge(uint64_t source, uint64_t target, Json metadata) {
  return {{"source", source},
          {"target", target},
          {"info",
           {{"type", "EdgeAttributes"},
            {"weight", 1.0},
            {"weighted", false},
            {"metadata", std::move(metadata)}}}};
}

Json SparkNode(uint64_t id, int layer, int partition, Json attributes) {
  return {{"id", id},
          {"layer", layer},
          {"partition", partition},
          {"attributes", std::move(attributes)}};
}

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
  const Layer layers[] = {{"building", sql::kGraphBuildings},
                          {"floor", sql::kGraphFloors},
                          {"room", sql::kGraphRooms},
                          {"object", sql::kGraphObjects},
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
  ForEachPair(*db, [&](const char* kind, const char* layer, char, int64_t a, int64_t b, Json m) {
    Json link = {{"source", Node(layer, a)}, {"target", Node(layer, b)}, {"kind", kind}};
    link.update(m);
    links.push_back(std::move(link));
  });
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

GraphJsonResult WriteSparkDsgGraph(const std::string& db_path, const std::string& out_path) {
  auto db = db::Database::Open(db_path, db::Database::Mode::kReadOnly);
  constexpr int kObjects = 2, kRooms = 4, kBuildings = 5, kAgents = 'a';
  Json nodes = Json::array(), edges = Json::array();
  // Labelspaces: COCO's ids for objects, the scene categories (then any other the rooms name)
  // for rooms. Spark-DSG reads a std::map<label, name>: a list of [label, name] pairs.
  std::map<std::string, uint32_t> room_labels;
  for (const std::string& c : SceneCategories()) room_labels.emplace(c, room_labels.size());
  Json object_space = Json::array();
  std::map<std::string, uint32_t> class_ids;
  db::Statement classes = db->Prepare(sql::kGraphClasses);
  while (classes.Step()) {
    class_ids[classes.Text(1)] = static_cast<uint32_t>(classes.Int(0));
    object_space.push_back({classes.Int(0), classes.Text(1)});
  }
  std::map<int64_t, uint64_t> building_of;  // building id -> its symbol
  db::Statement b = db->Prepare(sql::kGraphBuildings);
  while (b.Step()) {
    Json a = Attributes(b);
    const uint64_t id = Symbol('B', a["id"].get<int64_t>(), db_path);
    building_of[a["id"].get<int64_t>()] = id;
    const std::string name = a.value("name", std::string("building"));
    Json attrs = SemanticNode("SemanticNodeAttributes", a, name, 0,
                              Vec(Num(a, "center_x"), Num(a, "center_y"), Num(a, "center_z")),
                              AxisBox(a, "center"), 0);
    nodes.push_back(SparkNode(id, kBuildings, 0, std::move(attrs)));
  }
  if (nodes.empty()) Fail(db_path, ": holds no building (run `sg3d ingest` first)");
  const auto parent_of = [&](const Json& a) -> std::optional<uint64_t> {
    if (a.contains("room_id")) return Symbol('R', a["room_id"].get<int64_t>(), db_path);
    if (a.contains("building_id") && building_of.count(a["building_id"].get<int64_t>())) {
      return building_of.at(a["building_id"].get<int64_t>());
    }
    return std::nullopt;
  };
  db::Statement r = db->Prepare(sql::kGraphRooms);
  while (r.Step()) {
    Json a = Attributes(r);
    const std::string category = a.value("scene_category", std::string());
    if (!category.empty()) room_labels.emplace(category, room_labels.size());
    const uint32_t label = category.empty() ? 0 : room_labels.at(category);
    Json attrs = SemanticNode("RoomNodeAttributes", a, a.value("name", category), label,
                              Vec(Num(a, "location_x"), Num(a, "location_y"), Num(a, "location_z")),
                              AxisBox(a, "location"), label);
    attrs["semantic_class_probabilities"] = Json::object();
    const uint64_t id = Symbol('R', a["id"].get<int64_t>(), db_path);
    nodes.push_back(SparkNode(id, kRooms, 0, std::move(attrs)));
    if (building_of.count(a.value("building_id", int64_t{-1}))) {
      edges.push_back(
          SparkEdge(building_of.at(a["building_id"].get<int64_t>()), id, {{"kind", "parent"}}));
    }
  }
  db::Statement o = db->Prepare(sql::kGraphObjects);
  while (o.Step()) {
    Json a = Attributes(o);
    const std::string cls = a.value("class", std::string());
    const uint32_t label = class_ids.count(cls) ? class_ids.at(cls) : 0;
    // The oriented box where the attributes stage measured one, else the axis-aligned one.
    Json box = AxisBox(a, "location");
    Json rotation = Quat(1, 0, 0, 0);
    if (a.contains("obb_size_x") && a.contains("obb_qw")) {
      rotation = Quat(Num(a, "obb_qw"), Num(a, "obb_qx"), Num(a, "obb_qy"), Num(a, "obb_qz"));
      box = {{"type", "OBB"},
             {"dimensions", Vec(Num(a, "obb_size_x"), Num(a, "obb_size_y"), Num(a, "obb_size_z"))},
             {"world_P_center",
              Vec(Num(a, "obb_center_x"), Num(a, "obb_center_y"), Num(a, "obb_center_z"))},
             {"world_R_center", rotation}};
    }
    Json attrs = SemanticNode("ObjectNodeAttributes", a, cls, label,
                              Vec(Num(a, "location_x"), Num(a, "location_y"), Num(a, "location_z")),
                              std::move(box), label);
    attrs["mesh_connections"] = Json::array();  // the mesh stays in the database
    attrs["registered"] = false;
    attrs["world_R_object"] = std::move(rotation);
    const uint64_t id = Symbol('O', a["id"].get<int64_t>(), db_path);
    nodes.push_back(SparkNode(id, kObjects, 0, std::move(attrs)));
    if (const auto p = parent_of(a)) edges.push_back(SparkEdge(*p, id, {{"kind", "parent"}}));
  }
  // Cameras as agent poses: sg3d's camera-to-world rotation and centre; the timestamp is the
  // camera's order, the external key its sg3d id.
  size_t cameras = 0;
  db::Statement c = db->Prepare(sql::kGraphCameras);
  while (c.Step()) {
    Json a = Attributes(c);
    const int64_t cam = a["id"].get<int64_t>();
    const uint64_t id = Symbol('a', static_cast<int64_t>(cameras), db_path);
    Json attrs = {{"type", "AgentNodeAttributes"},
                  {"position", Vec(Num(a, "px"), Num(a, "py"), Num(a, "pz"))},
                  {"last_update_time_ns", 0},
                  {"is_active", false},
                  {"is_predicted", false},
                  {"metadata", a},
                  {"timestamp", cameras},
                  {"world_R_body", Quat(Num(a, "qw", 1), Num(a, "qx"), Num(a, "qy"), Num(a, "qz"))},
                  {"external_key", cam},
                  {"dbow_ids", nullptr},
                  {"dbow_values", nullptr}};
    nodes.push_back(SparkNode(id, kObjects, kAgents, std::move(attrs)));
    if (const auto p = parent_of(a)) edges.push_back(SparkEdge(*p, id, {{"kind", "parent"}}));
    ++cameras;
  }
  ForEachPair(*db, [&](const char* kind, const char*, char letter, int64_t a, int64_t b, Json m) {
    m["kind"] = kind;
    edges.push_back(
        SparkEdge(Symbol(letter, a, db_path), Symbol(letter, b, db_path), std::move(m)));
  });
  Json floors = Json::array();
  db::Statement f = db->Prepare(sql::kGraphFloors);
  while (f.Step()) floors.push_back(Attributes(f));
  Json room_space = Json::array();
  std::vector<std::pair<uint32_t, std::string>> by_label;
  for (const auto& [name, label] : room_labels) by_label.emplace_back(label, name);
  std::sort(by_label.begin(), by_label.end());
  for (const auto& [label, name] : by_label) room_space.push_back({label, name});
  Json layer_keys = Json::array({{{"layer", kObjects}, {"partition", 0}},
                                 {{"layer", 3}, {"partition", 0}},
                                 {{"layer", kRooms}, {"partition", 0}},
                                 {{"layer", kBuildings}, {"partition", 0}}});
  if (cameras) layer_keys.push_back({{"layer", kObjects}, {"partition", kAgents}});
  const auto key = [](int layer) { return Json{{"layer", layer}, {"partition", 0}}; };
  GraphJsonResult result{nodes.size(), edges.size()};
  const Json graph = {
      {"SPARK_DSG_header",
       {{"project_name", "main"}, {"version", {{"major", 1}, {"minor", 1}, {"patch", 3}}}}},
      {"directed", false},
      {"multigraph", false},
      {"layer_keys", std::move(layer_keys)},
      {"layer_names",
       {{"OBJECTS", key(kObjects)},
        {"AGENTS", key(kObjects)},
        {"PLACES", key(3)},
        {"ROOMS", key(kRooms)},
        {"BUILDINGS", key(kBuildings)}}},
      {"metadata",
       {{"labelspaces", {{"_l2p0", std::move(object_space)}, {"_l4p0", std::move(room_space)}}},
        {"sg3d", {{"source", db_path}, {"schema", db->SchemaVersion()}, {"floors", floors}}}}},
      {"nodes", std::move(nodes)},
      {"edges", std::move(edges)}};
  WriteFileWhole(out_path, graph.dump() + "\n");
  return result;
}

}  // namespace sg3d
