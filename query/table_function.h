// The shared machinery of the query layer's table-valued functions: an eponymous virtual table
// whose HIDDEN column `camera` is its argument (SELECT * FROM visibility(3)), optionally
// followed by a HIDDEN `scope` ('seen', the default, or 'all': spatial_order(3, 'all')), and a
// cursor over the rows SceneQuery computes for that camera. Each table is a file of its own
// (visibility_table.cc, ...) that supplies a `Table` struct:
//
//   struct Table {
//     static constexpr const char* kName = "occlusion";
//     static constexpr const char* kSchema = "CREATE TABLE x(occluder INTEGER, ..., camera
//     HIDDEN)"; enum Column { kOccluder, ..., kCamera };   // kCamera (then kScope) last
//     static constexpr bool kHasScope = false;            // true: a kScope column after kCamera
//     using Row = OcclusionRow;
//     static std::vector<Row> Rows(SceneQuery&, const CameraSpec&, Scope);
//     static void Result(sqlite3_context*, const Row&, int column);
//   };
#pragma once

#include <string>
#include <vector>

#include "query/connection.h"
#include "query/sqlite_api.h"
#include "util/error.h"

namespace sg3d::query {

void SetVtabError(sqlite3_vtab* vtab, const std::string& message);
// Text result, NULL for "".
void ResultText(sqlite3_context* ctx, const std::string& s);
// A scope argument: 'seen' or 'all'; fails naming what was expected.
Scope ScopeArgument(sqlite3_value* value);

template <typename Table>
class TableFunction {
 public:
  // Registers the table on `db` under Table::kName, sharing `connection`.
  static int Register(sqlite3* db, Connection* connection) {
    static const sqlite3_module module = Make();
    return sqlite3_create_module_v2(db, Table::kName, &module, connection, nullptr);
  }

 private:
  struct VTab {
    sqlite3_vtab base;
    Connection* connection;
  };
  struct Cursor {
    sqlite3_vtab_cursor base;
    std::vector<typename Table::Row> rows;
    size_t row = 0;
    sqlite3_value* camera = nullptr;
    Scope scope = Scope::kSeen;
  };

  static sqlite3_module Make() {
    sqlite3_module m{};
    m.xCreate = nullptr;  // eponymous only: visibility(3), never CREATE VIRTUAL TABLE
    m.xConnect = Connect;
    m.xBestIndex = BestIndex;
    m.xDisconnect = Disconnect;
    m.xDestroy = Disconnect;
    m.xOpen = Open;
    m.xClose = Close;
    m.xFilter = Filter;
    m.xNext = Next;
    m.xEof = Eof;
    m.xColumn = Column;
    m.xRowid = Rowid;
    return m;
  }

  static int Connect(sqlite3* db, void* aux, int, const char* const*, sqlite3_vtab** out,
                     char** err) {
    const int rc = sqlite3_declare_vtab(db, Table::kSchema);
    if (rc != SQLITE_OK) {
      *err = sqlite3_mprintf("%s: cannot declare the table", Table::kName);
      return rc;
    }
    auto* vtab = new VTab{};
    vtab->connection = static_cast<Connection*>(aux);
    *out = &vtab->base;
    return SQLITE_OK;
  }

  static int Disconnect(sqlite3_vtab* vtab) {
    sqlite3_free(vtab->zErrMsg);
    delete reinterpret_cast<VTab*>(vtab);
    return SQLITE_OK;
  }

  // The camera must be given. SQLite asks for plans without it too: once per term of an OR, for
  // other join orders, for subqueries. One whose camera (or scope) another table of the join
  // could pass in is refused (SQLITE_CONSTRAINT, as SQLite's own series.c does); one with no
  // camera at all gets a prohibitive cost, so that the planner takes it only when nothing else
  // can answer, and then Filter says the camera is missing. Refusing those with SQLITE_ERROR
  // failed every OR over the functions' columns. idxNum: bit 0 camera given, bit 1 scope given.
  static int BestIndex(sqlite3_vtab*, sqlite3_index_info* info) {
    int camera = -1, scope = -1;
    bool unusable = false;
    for (int i = 0; i < info->nConstraint; ++i) {
      const auto& c = info->aConstraint[i];
      const bool is_scope = [&] {
        if constexpr (Table::kHasScope) return c.iColumn == Table::kScope;
        return false;
      }();
      if ((c.iColumn != Table::kCamera && !is_scope) || c.op != SQLITE_INDEX_CONSTRAINT_EQ) {
        continue;
      }
      if (!c.usable) {
        unusable = true;
        continue;
      }
      (is_scope ? scope : camera) = i;
    }
    if (camera < 0) {
      if (unusable) return SQLITE_CONSTRAINT;  // another join order can pass the camera in
      info->estimatedCost = 1e300;
      info->estimatedRows = 1000000000;
      return SQLITE_OK;
    }
    if (unusable && scope < 0) return SQLITE_CONSTRAINT;
    info->aConstraintUsage[camera].argvIndex = 1;
    info->aConstraintUsage[camera].omit = 1;
    info->idxNum = 1;
    if (scope >= 0) {
      info->aConstraintUsage[scope].argvIndex = 2;
      info->aConstraintUsage[scope].omit = 1;
      info->idxNum |= 2;
    }
    info->estimatedCost = 1000;
    info->estimatedRows = 100;
    return SQLITE_OK;
  }

  static int Open(sqlite3_vtab*, sqlite3_vtab_cursor** out) {
    auto* c = new Cursor{};
    *out = &c->base;
    return SQLITE_OK;
  }

  static int Close(sqlite3_vtab_cursor* cur) {
    auto* c = reinterpret_cast<Cursor*>(cur);
    sqlite3_value_free(c->camera);
    delete c;
    return SQLITE_OK;
  }

  static int Filter(sqlite3_vtab_cursor* cur, int idx, const char*, int argc,
                    sqlite3_value** argv) {
    auto* c = reinterpret_cast<Cursor*>(cur);
    Connection& connection = *reinterpret_cast<VTab*>(cur->pVtab)->connection;
    c->rows.clear();
    c->row = 0;
    try {
      if (!(idx & 1) || argc < 1) {
        SetVtabError(cur->pVtab, std::string(Table::kName) +
                                     ": give a camera (an id or camera JSON), e.g. SELECT * FROM " +
                                     Table::kName + "(1)");
        return SQLITE_ERROR;
      }
      sqlite3_value_free(c->camera);
      c->camera = sqlite3_value_dup(argv[0]);
      const CameraSpec camera = connection.Camera(argv[0]);
      c->scope = (idx & 2) && argc >= 2 ? ScopeArgument(argv[1]) : Scope::kSeen;
      c->rows = Table::Rows(connection.Query(), camera, c->scope);
      return SQLITE_OK;
    } catch (const std::exception& e) {
      SetVtabError(cur->pVtab, std::string(Table::kName) + ": " + e.what());
      return SQLITE_ERROR;
    }
  }

  static int Next(sqlite3_vtab_cursor* cur) {
    ++reinterpret_cast<Cursor*>(cur)->row;
    return SQLITE_OK;
  }

  static int Eof(sqlite3_vtab_cursor* cur) {
    auto* c = reinterpret_cast<Cursor*>(cur);
    return c->row >= c->rows.size();
  }

  static int Column(sqlite3_vtab_cursor* cur, sqlite3_context* ctx, int column) {
    auto* c = reinterpret_cast<Cursor*>(cur);
    if (column == Table::kCamera) {
      sqlite3_result_value(ctx, c->camera);
    } else if (Table::kHasScope && column == Table::kCamera + 1) {
      ResultText(ctx, c->scope == Scope::kAll ? "all" : "seen");
    } else {
      Table::Result(ctx, c->rows[c->row], column);
    }
    return SQLITE_OK;
  }

  static int Rowid(sqlite3_vtab_cursor* cur, sqlite3_int64* id) {
    *id = static_cast<sqlite3_int64>(reinterpret_cast<Cursor*>(cur)->row);
    return SQLITE_OK;
  }
};

// Registration of each table (visibility_table.cc, occlusion_table.cc, spatial_order_table.cc)
// and of the scalar functions (amodal_mask.cc): SQLite result codes.
int RegisterVisibility(sqlite3* db, Connection* connection);
int RegisterOcclusion(sqlite3* db, Connection* connection);
int RegisterSpatialOrder(sqlite3* db, Connection* connection);
int RegisterSpatialRelation(sqlite3* db, Connection* connection);
int RegisterAmodalMask(sqlite3* db, Connection* connection);

}  // namespace sg3d::query
