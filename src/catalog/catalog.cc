#include "catalog/catalog.h"

#include <filesystem>
#include <map>
#include <set>
#include <sstream>

#include "db/database.h"
#include "sql/catalog_sql.h"
#include "util/error.h"
#include "util/progress.h"

namespace sg3d {

namespace fs = std::filesystem;

namespace {

// The tables a catalogue gathers, in an order where every reference points back, and how each
// column is moved: ids by the building's offsets (temp.catalog_offset o), the building column
// to the building's new id; any other column is copied as it is (s: the source row). The copy
// statements are made from the tables' column lists, so a migration's new column comes along.
struct TableCopy {
  const char* table;
  std::map<std::string, std::string> moved;  // column → expression
};

const std::vector<TableCopy>& Tables() {
  static const std::string node =
      "s.node_id + CASE s.node_type WHEN 'building' THEN o.building WHEN 'floor' THEN o.floor "
      "WHEN 'room' THEN o.room WHEN 'object' THEN o.object WHEN 'camera' THEN o.camera END";
  static const std::string row =
      "s.row_id + CASE s.table_name WHEN 'building' THEN o.building WHEN 'floor' THEN o.floor "
      "WHEN 'room' THEN o.room WHEN 'object' THEN o.object WHEN 'camera' THEN o.camera "
      "ELSE 0 END";
  static const std::vector<TableCopy> t = {
      {"building", {{"id", "o.new_building"}}},
      {"floor", {{"id", "s.id + o.floor"}, {"building_id", "o.new_building"}}},
      {"room",
       {{"id", "s.id + o.room"},
        {"building_id", "o.new_building"},
        {"floor_id", "s.floor_id + o.floor"}}},
      {"object",
       {{"id", "s.id + o.object"},
        {"building_id", "o.new_building"},
        {"room_id", "s.room_id + o.room"}}},
      {"camera",
       {{"id", "s.id + o.camera"},
        {"building_id", "o.new_building"},
        {"room_id", "s.room_id + o.room"}}},
      {"object_pair",
       {{"object_a", "s.object_a + o.object"},
        {"object_b", "s.object_b + o.object"},
        {"same_room_id", "s.same_room_id + o.room"},
        {"building_id", "o.new_building"}}},
      {"room_pair",
       {{"room_a", "s.room_a + o.room"},
        {"room_b", "s.room_b + o.room"},
        {"building_id", "o.new_building"}}},
      {"attribute",
       {{"id", "s.id + o.attribute"}, {"node_id", node}, {"building_id", "o.new_building"}}},
      {"object_box", {{"id", "s.id + o.object"}}},  // R*Trees: the ids are the nodes'
      {"room_box", {{"id", "s.id + o.room"}}},
      {"stage_run",
       {{"id", "s.id + o.stage_run"},
        {"cleared_by", "s.cleared_by + o.stage_run"},
        {"building_id", "o.new_building"}}},
      {"manual_change",
       {{"id", "s.id + o.manual_change"}, {"row_id", row}, {"building_id", "o.new_building"}}},
  };
  return t;
}

std::string Quote(const std::string& identifier) {
  std::string out = "\"";
  for (char c : identifier) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

std::vector<std::string> Columns(db::Database& db, const std::string& table,
                                 const std::string& schema) {
  db::Statement s = db.Prepare(sql::kCatalogColumns);
  s.BindAll(table, schema);
  std::vector<std::string> out;
  while (s.Step()) out.push_back(s.Text(0));
  return out;
}

// INSERT INTO main.T (columns) SELECT moved or copied FROM src.T s, temp.catalog_offset o. With
// CheckReferences, the one place besides `sg3d info` where identifiers are spliced: table names
// from Tables() and References(), column names from the schema or References(), each quoted.
std::string CopyStatement(db::Database& db, const TableCopy& t) {
  const std::vector<std::string> source = Columns(db, t.table, "src");
  const std::set<std::string> in_source(source.begin(), source.end());
  std::string columns, values;
  for (const std::string& c : Columns(db, t.table, "main")) {
    const auto m = t.moved.find(c);
    std::string value;
    if (m != t.moved.end()) {
      value = m->second;
    } else if (in_source.count(c)) {
      value = "s." + Quote(c);
    } else {
      continue;  // the catalogue's default
    }
    columns += (columns.empty() ? "" : ", ") + Quote(c);
    values += (values.empty() ? "" : ", ") + value;
  }
  return "INSERT INTO main." + Quote(t.table) + " (" + columns + ") SELECT " + values +
         " FROM src." + Quote(t.table) + " AS s, temp.catalog_offset AS o";
}

// The references a copy moves by offsets: each must be NULL or the integer id of a row of the
// source's own table, or the copy would link a row to another building's (a room_id 'abc' plus
// an offset is a number) or fail on a foreign key naming the catalogue.
struct Reference {
  const char *table, *column, *target;  // target "": an id of the node type in the row
  const char* row = "'row ' || s.rowid";  // names the row in a message (pairs have no rowid)
};
const std::vector<Reference>& References() {
  static const char* object_pair = "'pair (' || s.object_a || ', ' || s.object_b || ')'";
  static const char* room_pair = "'pair (' || s.room_a || ', ' || s.room_b || ')'";
  static const std::vector<Reference> r = {
      {"floor", "building_id", "building"},
      {"room", "building_id", "building"},
      {"room", "floor_id", "floor"},
      {"object", "building_id", "building"},
      {"object", "room_id", "room"},
      {"camera", "building_id", "building"},
      {"camera", "room_id", "room"},
      {"object_pair", "object_a", "object", object_pair},
      {"object_pair", "object_b", "object", object_pair},
      {"object_pair", "same_room_id", "room", object_pair},
      {"room_pair", "room_a", "room", room_pair},
      {"room_pair", "room_b", "room", room_pair},
      {"attribute", "node_id", ""},
      {"object_box", "id", "object"},
      {"room_box", "id", "room"},
      {"manual_change", "row_id", ""},
  };
  return r;
}

// Fails naming the source, the table, the row and the column of the first reference that is not
// an id of its table in the source (run with the source attached as src).
void CheckReferences(db::Database& cat, const std::string& source) {
  for (const Reference& r : References()) {
    const std::string col = "s." + Quote(r.column);
    std::string bad = "typeof(" + col + ") <> 'integer'";
    if (*r.target) bad += " OR " + col + " NOT IN (SELECT id FROM src." + Quote(r.target) + ")";
    db::Statement s = cat.Prepare("SELECT " + std::string(r.row) + ", quote(" + col +
                                  ") FROM src." + Quote(r.table) + " AS s WHERE " + col +
                                  " IS NOT NULL AND (" + bad + ") LIMIT 1");
    if (s.Step()) {
      Fail(source, ": ", r.table, " ", s.Text(0), ": ", r.column, " = ", s.Text(1),
           *r.target ? std::string(" is not the id of a ") + r.target + " of this database"
                     : std::string(" is not an integer id"));
    }
  }
}

struct Source {
  std::string path;      // canonical
  std::string building;  // its name
  int version = 0;
  uintmax_t bytes = 0;
};

}  // namespace

bool IsCatalog(const std::string& path) {
  auto db = db::Database::Open(path, db::Database::Mode::kReadOnly);
  db::Statement s = db->Prepare(sql::kCatalogIs);
  return s.Step() && s.Int(0) > 0;
}

CatalogResult AddToCatalog(const std::string& out, const std::vector<std::string>& databases) {
  if (databases.empty()) Fail("catalog: give at least one building database");
  // Every source checked before anything is written.
  std::vector<Source> sources;
  std::set<std::string> seen;
  const std::string out_path =
      fs::exists(out) ? fs::canonical(out).string() : fs::absolute(out).lexically_normal().string();
  for (const std::string& path : databases) {
    if (!fs::exists(path)) Fail(path, ": no such database");
    Source src;
    src.path = fs::canonical(path).string();
    if (src.path == out_path) Fail(path, ": is the catalogue itself");
    if (!seen.insert(src.path).second) continue;  // given twice: once is enough
    auto db = db::Database::Open(path, db::Database::Mode::kReadOnly);
    src.version = db->SchemaVersion();
    {
      db::Statement s = db->Prepare(sql::kCatalogIs);
      if (s.Step() && s.Int(0) > 0) Fail(path, ": is a catalogue, not a building's database");
    }
    db::Statement b = db->Prepare(sql::kCatalogBuildingOfSource);
    b.Step();
    if (b.Int(0) != 1) {
      Fail(path, ": holds ", b.Int(0),
           " buildings; a catalogue takes databases of one building (run ingest first)");
    }
    src.building = b.Text(1);
    src.bytes = fs::file_size(path);
    sources.push_back(std::move(src));
  }

  const bool existed = fs::exists(out);
  if (existed && !IsCatalog(out)) {
    auto probe = db::Database::Open(out, db::Database::Mode::kReadOnly);
    db::Statement b = probe->Prepare(sql::kCatalogBuildingOfSource);
    if (b.Step() && b.Int(0) > 0) {
      Fail(out, ": is a building's database, not a catalogue (give a new file for the catalogue)");
    }
  }
  auto cat = db::Database::Open(out, db::Database::Mode::kCreate);
  const int version = cat->SchemaVersion();
  {
    std::ostringstream mismatch;
    for (const Source& s : sources) {
      if (s.version != version)
        mismatch << (mismatch.tellp() ? ", " : "") << s.path << " (version " << s.version << ")";
    }
    if (mismatch.tellp()) {
      Fail("catalog: schema versions differ: the catalogue ", out, " is version ", version,
           ", but ", mismatch.str(), " (run `sg3d migrate` on them)");
    }
  }
  {
    db::Statement is = cat->Prepare(sql::kCatalogIs);
    if (!(is.Step() && is.Int(0) > 0)) {
      db::Transaction t(*cat);
      cat->Exec(sql::kCatalogCreate);
      t.Commit();
    }
  }
  cat->Exec(sql::kCatalogOffsetsTable);

  CatalogResult result;
  Progress progress("catalog", "buildings", sources.size());
  db::Statement attach = cat->Prepare("ATTACH DATABASE ?1 AS src");
  for (const Source& s : sources) {
    attach.Run(s.path);
    try {
      CheckReferences(*cat, s.path);
      db::Transaction t(*cat);
      db::Statement find = cat->Prepare(sql::kCatalogFindSource);
      find.BindAll(s.path);
      if (find.Step()) {
        const int64_t old = find.Int(0);
        for (std::string_view q : {sql::kCatalogDeletePairs, sql::kCatalogDeleteRoomPairs,
                                   sql::kCatalogDeleteAttributes, sql::kCatalogDeleteStageRuns,
                                   sql::kCatalogDeleteManualChanges, sql::kCatalogDeleteBuilding}) {
          cat->Prepare(q).Run(old);
        }
        cat->Exec(sql::kCatalogDeleteBoxes);  // the R*Trees have no building column
        ++result.replaced;
      } else {
        ++result.added;
      }
      cat->Exec(sql::kCatalogSetOffsets);
      for (const TableCopy& table : Tables()) cat->Exec(CopyStatement(*cat, table));
      cat->Prepare(sql::kCatalogRecordSource).Run(s.path, s.version, static_cast<int64_t>(s.bytes));
      t.Commit();
    } catch (...) {
      cat->Exec("DETACH DATABASE src");
      throw;
    }
    cat->Exec("DETACH DATABASE src");
    progress.Add();
  }
  db::Statement c = cat->Prepare(sql::kCatalogCounts);
  c.Step();
  result.buildings = c.Int(0), result.rooms = c.Int(1), result.objects = c.Int(2),
  result.cameras = c.Int(3);
  return result;
}

}  // namespace sg3d
