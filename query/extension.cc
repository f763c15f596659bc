// The query layer as SQL: registration of its tables and functions on a connection, and the
// loadable module's entry points. Compiled into the CLI (libsqlite3) and, with
// SG3D_SQLITE_EXTENSION, into build/lib/sg3d.so, where every sqlite3_* call goes through the
// host's API table.
//
//   sqlite3 building.db ".load build/lib/sg3d" "SELECT * FROM occlusion(1) LIMIT 5"
//   sqlite3 :memory: ".restore building.db" ".load build/lib/sg3d" "SELECT * FROM visibility(1)"
#include "query/sqlite_api.h"
#ifdef SG3D_SQLITE_EXTENSION
SQLITE_EXTENSION_INIT1
#endif

#include <nlohmann/json.hpp>
#include <string>

#include "db/migrations.h"
#include "query/extension.h"
#include "query/table_function.h"
#include "sql/query_sql.h"
#include "util/json_fields.h"

namespace sg3d::query {

db::Database& Connection::Db() {
  if (!db_) {
    const char* file = sqlite3_db_filename(host_, "main");
    db_ = db::Database::Borrow(host_, file && *file ? file : ":memory:");
  }
  return *db_;
}

SceneQuery& Connection::Query() {
  if (!query_) query_ = std::make_unique<SceneQuery>(Db());
  return *query_;
}

// A catalogue holds no meshes: the camera functions refuse it, naming the building's own
// database (the one of the building the camera JSON names, if it names one).
void Connection::RefuseCatalog(sqlite3_value* v) {
  if (!is_catalog_) {
    db::Statement s = Db().Prepare(sql::kQueryIsCatalog);
    is_catalog_ = s.Step() && s.Int(0) > 0 ? 1 : 0;
  }
  if (*is_catalog_ == 0) return;
  std::string building;
  if (sqlite3_value_type(v) == SQLITE_TEXT) {
    const nlohmann::json j =
        nlohmann::json::parse(reinterpret_cast<const char*>(sqlite3_value_text(v)),
                              json_fields::DepthLimit("camera JSON"), false);
    if (j.is_object() && j.contains("building") && j["building"].is_string()) {
      building = j["building"];
    }
  }
  db::Statement p = db_->Prepare(sql::kQueryCatalogPath);
  p.BindAll(building);
  if (!building.empty() && !p.Step()) {
    Fail("this is a catalogue (sg3d catalog) and it has no building named '", building, "'");
  }
  if (!building.empty()) {
    Fail("this is a catalogue (sg3d catalog), which holds no meshes: run the camera functions on ",
         building, "'s own database, ", p.Text(0));
  }
  Fail(
      "this is a catalogue (sg3d catalog), which holds no meshes: run the camera functions on "
      "the building's own database (catalog_source.database_path)");
}

CameraSpec Connection::Camera(sqlite3_value* v) {
  RefuseCatalog(v);
  switch (sqlite3_value_type(v)) {
    case SQLITE_INTEGER:
      return Query().StoredCamera(sqlite3_value_int64(v));
    case SQLITE_TEXT: {
      const std::string text(reinterpret_cast<const char*>(sqlite3_value_text(v)),
                             static_cast<size_t>(sqlite3_value_bytes(v)));
      const size_t first = text.find_first_not_of(" \t\r\n");
      if (first == std::string::npos || text[first] != '{') {  // not JSON: a name or an id
        return Query().NamedCamera(text);
      }
      CameraSpec c = CameraFromJson(text);  // validate before building the scene
      Query();
      return c;
    }
    case SQLITE_NULL:
      Fail("camera is NULL: expected a camera id or a camera JSON text");
    default:
      Fail("camera: expected a camera id (integer) or a camera JSON text");
  }
}

void SetVtabError(sqlite3_vtab* vtab, const std::string& message) {
  sqlite3_free(vtab->zErrMsg);
  vtab->zErrMsg = sqlite3_mprintf("%s", message.c_str());
}

void ResultText(sqlite3_context* ctx, const std::string& s) {
  if (s.empty()) {
    sqlite3_result_null(ctx);
  } else {
    sqlite3_result_text(ctx, s.c_str(), static_cast<int>(s.size()), SQLITE_TRANSIENT);
  }
}

Scope ScopeArgument(sqlite3_value* value) {
  const unsigned char* t = sqlite3_value_type(value) == SQLITE_TEXT ? sqlite3_value_text(value)
                                                                     : nullptr;
  const std::string s = t ? reinterpret_cast<const char*>(t) : "";
  if (s == "seen") return Scope::kSeen;
  if (s == "all") return Scope::kAll;
  Fail("scope: expected 'seen' (the objects the camera sees) or 'all'");
}

namespace {

void DeleteConnection(void* p) { delete static_cast<Connection*>(p); }

// sg3d_version(): the software version of the loaded query layer. Deterministic and innocuous:
// it reads nothing but the build.
void Version(sqlite3_context* ctx, int, sqlite3_value**) {
  sqlite3_result_text(ctx, db::SoftwareVersion(), -1, SQLITE_STATIC);
}

}  // namespace

int RegisterFunctions(sqlite3* db, char** error) {
  auto* connection = new Connection(db);
  // The connection's state lives as long as the connection: sg3d_version owns it (its
  // destructor runs when the host closes, or at once if registration fails).
  int rc = sqlite3_create_function_v2(db, "sg3d_version", 0,
                                      SQLITE_UTF8 | SQLITE_DETERMINISTIC | SQLITE_INNOCUOUS,
                                      connection, Version, nullptr, nullptr, DeleteConnection);
  if (rc != SQLITE_OK) {
    if (error) *error = sqlite3_mprintf("sg3d: cannot register sg3d_version");
    return rc;
  }
  static const struct {
    const char* name;
    int (*add)(sqlite3*, Connection*);
  } kParts[] = {
      {"visibility", RegisterVisibility},
      {"occlusion", RegisterOcclusion},
      {"spatial_order", RegisterSpatialOrder},
      {"spatial_relation", RegisterSpatialRelation},
      {"amodal_mask", RegisterAmodalMask},
  };
  for (const auto& part : kParts) {
    rc = part.add(db, connection);
    if (rc != SQLITE_OK) {
      if (error) *error = sqlite3_mprintf("sg3d: cannot register %s", part.name);
      return rc;
    }
  }
  return SQLITE_OK;
}

}  // namespace sg3d::query

#ifdef SG3D_SQLITE_EXTENSION
extern "C" __attribute__((visibility("default"))) int sqlite3_sg3d_init(
    sqlite3* db, char** error, const sqlite3_api_routines* api) {
  SQLITE_EXTENSION_INIT2(api);
  return sg3d::query::RegisterFunctions(db, error);
}

// `.load build/lib/sg3d` looks up sqlite3_extension_init first, in this module and then in its
// dependencies (GDAL, for one, exports its own): ours must be found first.
extern "C" __attribute__((visibility("default"))) int sqlite3_extension_init(
    sqlite3* db, char** error, const sqlite3_api_routines* api) {
  return sqlite3_sg3d_init(db, error, api);
}
#endif
