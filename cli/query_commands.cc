// sg3d sql, show and mask: the query layer for people (docs/QUERY.md).
#include <charconv>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <optional>

#include "cli/commands.h"
#include "cli/parse.h"
#include "db/database.h"
#include "db/readers.h"
#include "db/table_text.h"
#include "query/extension.h"
#include "sql/show_sql.h"
#include "util/error.h"

namespace sg3d::cli {

namespace {

// Opens an existing database with the query functions registered on the connection.
std::unique_ptr<db::Database> OpenWithQueries(const std::string& path, db::Database::Mode mode) {
  auto db = db::Database::Open(path, mode);
  char* error = nullptr;
  if (query::RegisterFunctions(db->RawHandle(), &error) != 0) {
    const std::string message = error ? error : "cannot register the query functions";
    Fail(path, ": ", message);
  }
  return db;
}

void Section(const char* title, db::Statement& s, size_t max_rows = 30) {
  std::printf("\n%s\n%s", title, db::FormatTable(s, max_rows).c_str());
}

}  // namespace

int RunSql(int argc, char** argv) {
  CLI::App app{
      "Run one SQL statement on a database, with the query layer's functions: "
      "visibility(camera), occlusion(camera), spatial_order(camera[, scope]), "
      "spatial_relation(camera[, scope]), amodal_mask(camera, object[, kind[, format]]). A camera is a stored camera's id, name or camera JSON "
      "(docs/QUERY.md).",
      "sg3d sql"};
  std::string db_path, sql;
  bool json = false;
  size_t max_rows = 1000;
  app.add_option("DB", db_path, "database file")->required();
  app.add_option("SQL", sql, "one or more statements, run in order as one transaction")->required();
  app.add_flag("--json", json, "print the rows as a JSON array of objects");
  app.add_option("--max-rows", max_rows, "rows to print (text output)")->capture_default_str();
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  if (sql.find_first_not_of(" \t\r\n;") == std::string::npos) Fail("sql: the statement is empty");
  auto db = OpenWithQueries(db_path, db::Database::Mode::kExisting);
  // Every statement runs, in order, inside one savepoint: a failing one undoes those before it
  // (the file is as it was), and none is silently left out.
  db->Exec("SAVEPOINT sg3d_sql");
  std::string out;
  std::string_view rest = sql;
  for (int k = 1;; ++k) {
    size_t used = 0;
    std::optional<db::Statement> prepared;
    try {
      prepared.emplace(db->PrepareFirst(rest, &used));
    } catch (const Error& e) {
      Fail("sql: statement ", k, ": ", e.what(), " (nothing was changed)");
    }
    db::Statement& s = *prepared;
    rest.remove_prefix(used);
    if (!s.has_statement()) break;
    std::string first;
    for (char c : s.Sql().substr(0, 12)) first += static_cast<char>(std::toupper(c));
    for (const char* word : {"BEGIN", "COMMIT", "END", "ROLLBACK", "SAVEPOINT", "RELEASE"}) {
      if (first.rfind(word, 0) == 0) {
        Fail("sql: statement ", k, " (", word,
             "): sg3d sql runs all statements as one transaction; leave out transaction control");
      }
    }
    try {
      if (s.ColumnCount() == 0) {  // a write: say what it did
        while (s.Step()) {
        }
        const bool dml = first.rfind("INSERT", 0) == 0 || first.rfind("UPDATE", 0) == 0 ||
                         first.rfind("DELETE", 0) == 0 || first.rfind("REPLACE", 0) == 0;
        if (!json && dml) out += "(" + std::to_string(db->Changes()) + " rows changed)\n";
      } else {
        out += json ? db::FormatJson(s) + "\n" : db::FormatTable(s, max_rows);
      }
    } catch (const Error& e) {
      Fail("sql: statement ", k, ": ", e.what(), " (nothing was changed)");
    }
  }
  db->Exec("RELEASE sg3d_sql");
  std::cout << out;
  return 0;
}

int RunShow(int argc, char** argv) {
  CLI::App app{
      "Everything the database knows about one node, readably: an object (attributes, parent "
      "room, same-room objects, nearest objects, relative magnitude; with --camera also "
      "visibility, occlusion and spatial order in that view), a room or a camera.",
      "sg3d show"};
  std::string db_path, node, camera, id_text;
  app.add_option("DB", db_path, "database file")->required();
  app.add_option("NODE", node, "object, room or camera")->required();
  app.add_option("ID", id_text, "the node's id (a camera's name also)")->required();
  app.add_option("--camera", camera, "a camera id, name or camera JSON: add what that view shows");
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  auto db = OpenWithQueries(db_path, db::Database::Mode::kReadOnly);
  int64_t id = 0;
  if (node == "camera") {
    id = db::FindCamera(*db, id_text);
  } else {
    const auto r = std::from_chars(id_text.data(), id_text.data() + id_text.size(), id);
    if (r.ec != std::errc() || r.ptr != id_text.data() + id_text.size()) {
      Fail("show: ", node, " ID must be an integer id, got '", id_text, "'");
    }
  }
  auto stmt = [&](std::string_view sql, bool with_camera = false) {
    db::Statement s = db->Prepare(sql);
    s.Bind(1, static_cast<long long>(id));
    if (with_camera) s.Bind(2, camera);  // id, name or JSON: the functions decide
    return s;
  };
  if (node == "object") {
    db::Statement head = stmt(sql::kShowObject);
    const std::string record = db::FormatRecord(head);
    if (record.empty()) Fail(db_path, ": no object with id ", id);
    std::printf("object %lld\n%s", static_cast<long long>(id), record.c_str());
    db::Statement same = stmt(sql::kShowObjectSameRoom);
    Section("same parent room:", same);
    db::Statement near = stmt(sql::kShowObjectNearest);
    Section("nearest objects (surface distance):", near);
    db::Statement mag = stmt(sql::kShowObjectMagnitude);
    Section("relative magnitude (this object's volume against the others'):", mag);
    db::Statement support = stmt(sql::kShowObjectSupport);
    Section("support and containment (this object is ... the other):", support);
    if (!camera.empty()) {
      std::printf("\nin camera %s:\n", camera.c_str());
      db::Statement vis = stmt(sql::kShowObjectVisibility, true);
      Section("visibility:", vis);
      db::Statement by = stmt(sql::kShowObjectOccludedBy, true);
      Section("occluded by:", by);
      db::Statement occ = stmt(sql::kShowObjectOccludes, true);
      Section("occludes:", occ);
      db::Statement sp = stmt(sql::kShowObjectSpatial, true);
      Section("spatial relations (this object is ... the other; objects the camera sees):", sp);
    }
  } else if (node == "room") {
    if (!camera.empty()) Fail("show: --camera applies to objects");
    db::Statement head = stmt(sql::kShowRoom);
    const std::string record = db::FormatRecord(head);
    if (record.empty()) Fail(db_path, ": no room with id ", id);
    std::printf("room %lld\n%s", static_cast<long long>(id), record.c_str());
    db::Statement objects = stmt(sql::kShowRoomObjects);
    Section("objects:", objects);
    db::Statement cams = stmt(sql::kShowRoomCameras);
    Section("cameras:", cams);
    db::Statement mag = stmt(sql::kShowRoomMagnitude);
    Section("relative magnitude (floor area against the other rooms'):", mag);
  } else if (node == "camera") {
    if (!camera.empty()) Fail("show: --camera applies to objects");
    db::Statement head = stmt(sql::kShowCamera);
    const std::string record = db::FormatRecord(head);
    if (record.empty()) Fail(db_path, ": no camera with id ", id);
    std::printf("camera %lld\n%s", static_cast<long long>(id), record.c_str());
    db::Statement vis = db->Prepare(sql::kShowCameraVisible);
    vis.Bind(1, static_cast<long long>(id));
    Section("visible objects:", vis, 100);
  } else {
    Fail("show: unknown node type '", node, "' (expected object, room or camera)");
  }
  return 0;
}

int RunMask(int argc, char** argv) {
  CLI::App app{"Write an object's mask in a camera's view as PNG (white = inside).", "sg3d mask"};
  std::string db_path, camera, out, kind = "amodal";
  int64_t object = 0;
  app.add_option("DB", db_path, "database file")->required();
  app.add_option("--camera", camera, "a camera id, name or camera JSON")->required();
  app.add_option("--object", object, "object id")->required();
  app.add_option("--kind", kind, "amodal, visible or occluded")->capture_default_str();
  app.add_option("-o,--out", out, "PNG file to write")->required();
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  auto db = OpenWithQueries(db_path, db::Database::Mode::kReadOnly);
  db::Statement s = db->Prepare(sql::kMaskPng);
  s.Bind(1, camera);
  s.Bind(2, static_cast<long long>(object)).Bind(3, kind);
  s.Step();
  const db::BlobView png = s.Blob(0);
  std::ofstream f(out, std::ios::binary);
  if (!f.write(static_cast<const char*>(png.data), static_cast<std::streamsize>(png.size))) {
    Fail(out, ": cannot write the mask");
  }
  std::printf("wrote %s (%s mask of object %lld)\n", out.c_str(), kind.c_str(),
              static_cast<long long>(object));
  return 0;
}

}  // namespace sg3d::cli
