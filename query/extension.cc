// Compiled with SQLITE_CORE for the CLI, without it for the loadable module: then every
// sqlite3_* call in this file goes through the host's API table (sqlite3ext.h).
#ifdef SQLITE_CORE
#include <sqlite3.h>
#else
#include <sqlite3ext.h>
SQLITE_EXTENSION_INIT1
#endif

#include <png.h>

#include <cstring>
#include <memory>
#include <string>
#include <vector>

#include "query/extension.h"
#include "query/scene_query.h"
#include "util/error.h"

namespace sg3d::query {

namespace {

// One per connection, shared by its functions: the SceneQuery is built on first use, from the
// connection's main database file.
struct Context {
  sqlite3* host = nullptr;
  std::unique_ptr<SceneQuery> query;
  SceneQuery& Get() {
    if (!query) {
      const char* path = sqlite3_db_filename(host, "main");
      if (!path || !*path) {
        Fail("the sg3d query functions need a database file (this connection has none)");
      }
      query = std::make_unique<SceneQuery>(path);
    }
    return *query;
  }
};

CameraSpec Camera(Context& ctx, sqlite3_value* v) {
  switch (sqlite3_value_type(v)) {
    case SQLITE_INTEGER:
      return ctx.Get().StoredCamera(sqlite3_value_int64(v));
    case SQLITE_TEXT: {
      const std::string text(reinterpret_cast<const char*>(sqlite3_value_text(v)),
                             static_cast<size_t>(sqlite3_value_bytes(v)));
      const bool digits =
          !text.empty() && text.find_first_not_of("0123456789") == std::string::npos;
      if (digits) return ctx.Get().StoredCamera(std::stoll(text));
      CameraSpec c = CameraFromJson(text);  // validate before building the scene
      ctx.Get();
      return c;
    }
    case SQLITE_NULL:
      Fail("camera is NULL: expected a camera id or a camera JSON text");
    default:
      Fail("camera: expected a camera id (integer) or a camera JSON text");
  }
}

// --- table-valued functions ----------------------------------------------------------------

enum class Table { kVisibility, kOcclusion, kSpatialOrder };

const char* Schema(Table t) {
  switch (t) {
    case Table::kVisibility:
      return "CREATE TABLE x(object_id INTEGER, class TEXT, visible_pixels INTEGER, "
             "amodal_pixels INTEGER, occluded_fraction REAL, truncated_fraction REAL, "
             "bbox_x INTEGER, bbox_y INTEGER, bbox_w INTEGER, bbox_h INTEGER, camera HIDDEN)";
    case Table::kOcclusion:
      return "CREATE TABLE x(occluder INTEGER, occludee INTEGER, pixels INTEGER, fraction REAL, "
             "camera HIDDEN)";
    default:
      return "CREATE TABLE x(kind TEXT, a INTEGER, b INTEGER, horizontal TEXT, depth TEXT, "
             "vertical TEXT, camera HIDDEN)";
  }
}

int CameraColumn(Table t) { return t == Table::kVisibility ? 10 : t == Table::kOcclusion ? 4 : 6; }

const char* Name(Table t) {
  return t == Table::kVisibility  ? "visibility"
         : t == Table::kOcclusion ? "occlusion"
                                  : "spatial_order";
}

struct Module {
  Table table;
  std::shared_ptr<Context> ctx;
};

struct VTab {
  sqlite3_vtab base;
  Module* module;
};

struct Cursor {
  sqlite3_vtab_cursor base;
  std::vector<VisibilityRow> visibility;
  std::vector<OcclusionRow> occlusion;
  std::vector<SpatialRow> spatial;
  size_t row = 0, rows = 0;
  sqlite3_value* camera = nullptr;
};

void SetError(sqlite3_vtab* vtab, const std::string& message) {
  sqlite3_free(vtab->zErrMsg);
  vtab->zErrMsg = sqlite3_mprintf("%s", message.c_str());
}

int Connect(sqlite3* db, void* aux, int, const char* const*, sqlite3_vtab** out, char** err) {
  auto* module = static_cast<Module*>(aux);
  const int rc = sqlite3_declare_vtab(db, Schema(module->table));
  if (rc != SQLITE_OK) {
    *err = sqlite3_mprintf("%s: cannot declare the table", Name(module->table));
    return rc;
  }
  auto* vtab = new VTab{};
  vtab->module = module;
  *out = &vtab->base;
  return SQLITE_OK;
}

int Disconnect(sqlite3_vtab* vtab) {
  sqlite3_free(vtab->zErrMsg);
  delete reinterpret_cast<VTab*>(vtab);
  return SQLITE_OK;
}

int BestIndex(sqlite3_vtab* vtab, sqlite3_index_info* info) {
  const int camera = CameraColumn(reinterpret_cast<VTab*>(vtab)->module->table);
  bool unusable = false;
  for (int i = 0; i < info->nConstraint; ++i) {
    const auto& c = info->aConstraint[i];
    if (c.iColumn != camera || c.op != SQLITE_INDEX_CONSTRAINT_EQ) continue;
    if (!c.usable) {
      unusable = true;
      continue;
    }
    info->aConstraintUsage[i].argvIndex = 1;
    info->aConstraintUsage[i].omit = 1;
    info->idxNum = 1;
    info->estimatedCost = 1000;
    return SQLITE_OK;
  }
  if (unusable) return SQLITE_CONSTRAINT;  // the planner must pass the camera in
  info->idxNum = 0;
  info->estimatedCost = 1e12;
  return SQLITE_OK;
}

int Open(sqlite3_vtab*, sqlite3_vtab_cursor** out) {
  auto* c = new Cursor{};
  *out = &c->base;
  return SQLITE_OK;
}

int Close(sqlite3_vtab_cursor* cur) {
  auto* c = reinterpret_cast<Cursor*>(cur);
  sqlite3_value_free(c->camera);
  delete c;
  return SQLITE_OK;
}

int Filter(sqlite3_vtab_cursor* cur, int idx, const char*, int argc, sqlite3_value** argv) {
  auto* c = reinterpret_cast<Cursor*>(cur);
  auto* vtab = reinterpret_cast<VTab*>(cur->pVtab);
  const Table t = vtab->module->table;
  c->row = c->rows = 0;
  try {
    if (idx != 1 || argc < 1) Fail("give a camera, e.g. SELECT * FROM ", Name(t), "(3)");
    sqlite3_value_free(c->camera);
    c->camera = sqlite3_value_dup(argv[0]);
    const CameraSpec camera = Camera(*vtab->module->ctx, argv[0]);
    SceneQuery& q = vtab->module->ctx->Get();
    if (t == Table::kVisibility) {
      c->visibility = q.Visibility(camera);
      c->rows = c->visibility.size();
    } else if (t == Table::kOcclusion) {
      c->occlusion = q.Occlusion(camera);
      c->rows = c->occlusion.size();
    } else {
      c->spatial = q.SpatialOrder(camera);
      c->rows = c->spatial.size();
    }
    return SQLITE_OK;
  } catch (const std::exception& e) {
    SetError(cur->pVtab, std::string(Name(t)) + ": " + e.what());
    return SQLITE_ERROR;
  }
}

int Next(sqlite3_vtab_cursor* cur) {
  ++reinterpret_cast<Cursor*>(cur)->row;
  return SQLITE_OK;
}

int Eof(sqlite3_vtab_cursor* cur) {
  auto* c = reinterpret_cast<Cursor*>(cur);
  return c->row >= c->rows;
}

void Text(sqlite3_context* ctx, const std::string& s) {
  if (s.empty()) {
    sqlite3_result_null(ctx);
  } else {
    sqlite3_result_text(ctx, s.c_str(), static_cast<int>(s.size()), SQLITE_TRANSIENT);
  }
}

int Column(sqlite3_vtab_cursor* cur, sqlite3_context* ctx, int col) {
  auto* c = reinterpret_cast<Cursor*>(cur);
  const Table t = reinterpret_cast<VTab*>(cur->pVtab)->module->table;
  if (col == CameraColumn(t)) {
    sqlite3_result_value(ctx, c->camera);
    return SQLITE_OK;
  }
  if (t == Table::kVisibility) {
    const VisibilityRow& r = c->visibility[c->row];
    const bool box = r.visible_pixels > 0;
    switch (col) {
      case 0:
        sqlite3_result_int64(ctx, r.object_id);
        break;
      case 1:
        Text(ctx, r.cls);
        break;
      case 2:
        sqlite3_result_int64(ctx, r.visible_pixels);
        break;
      case 3:
        sqlite3_result_int64(ctx, r.amodal_pixels);
        break;
      case 4:
        sqlite3_result_double(ctx, r.occluded_fraction);
        break;
      case 5:
        if (r.truncated_fraction) {
          sqlite3_result_double(ctx, *r.truncated_fraction);
        } else {
          sqlite3_result_null(ctx);
        }
        break;
      default: {
        const int v[] = {r.bbox_x, r.bbox_y, r.bbox_w, r.bbox_h};
        if (box) {
          sqlite3_result_int(ctx, v[col - 6]);
        } else {
          sqlite3_result_null(ctx);
        }
      }
    }
  } else if (t == Table::kOcclusion) {
    const OcclusionRow& r = c->occlusion[c->row];
    switch (col) {
      case 0:
        sqlite3_result_int64(ctx, r.occluder);
        break;
      case 1:
        sqlite3_result_int64(ctx, r.occludee);
        break;
      case 2:
        sqlite3_result_int64(ctx, r.pixels);
        break;
      default:
        sqlite3_result_double(ctx, r.fraction);
        break;
    }
  } else {
    const SpatialRow& r = c->spatial[c->row];
    switch (col) {
      case 0:
        Text(ctx, r.kind);
        break;
      case 1:
        sqlite3_result_int64(ctx, r.a);
        break;
      case 2:
        sqlite3_result_int64(ctx, r.b);
        break;
      case 3:
        Text(ctx, r.horizontal);
        break;
      case 4:
        Text(ctx, r.depth);
        break;
      default:
        Text(ctx, r.vertical);
        break;
    }
  }
  return SQLITE_OK;
}

int Rowid(sqlite3_vtab_cursor* cur, sqlite3_int64* id) {
  *id = static_cast<sqlite3_int64>(reinterpret_cast<Cursor*>(cur)->row);
  return SQLITE_OK;
}

sqlite3_module MakeModule() {
  sqlite3_module m{};
  m.iVersion = 0;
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

// --- amodal_mask(camera, object [, kind [, format]]) ---------------------------------------

// 8-bit grey PNG, 255 inside (libpng's simplified API; no OpenCV here, whose image codecs
// would pull a hundred libraries into every connection that loads the module).
std::vector<uint8_t> EncodeMaskPng(const Rle& rle) {
  std::vector<uint8_t> bits = DecodeMask(rle);
  for (auto& b : bits) b = b ? 255 : 0;
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  image.width = static_cast<png_uint_32>(rle.width);
  image.height = static_cast<png_uint_32>(rle.height);
  image.format = PNG_FORMAT_GRAY;
  png_alloc_size_t size = 0;
  if (!png_image_write_to_memory(&image, nullptr, &size, 0, bits.data(), 0, nullptr)) {
    Fail("amodal_mask: cannot encode the PNG (", image.message, ")");
  }
  std::vector<uint8_t> out(size);
  if (!png_image_write_to_memory(&image, out.data(), &size, 0, bits.data(), 0, nullptr)) {
    Fail("amodal_mask: cannot encode the PNG (", image.message, ")");
  }
  out.resize(size);
  return out;
}

std::string Arg(sqlite3_value* v, const char* what, const char* fallback) {
  if (!v) return fallback;
  if (sqlite3_value_type(v) != SQLITE_TEXT) Fail("amodal_mask: ", what, " must be text");
  return reinterpret_cast<const char*>(sqlite3_value_text(v));
}

void AmodalMask(sqlite3_context* ctx, int argc, sqlite3_value** argv) {
  auto* context = static_cast<std::shared_ptr<Context>*>(sqlite3_user_data(ctx));
  try {
    if (argc < 2 || argc > 4) Fail("amodal_mask(camera, object[, kind[, format]])");
    if (sqlite3_value_type(argv[1]) != SQLITE_INTEGER) {
      Fail("amodal_mask: object must be an object id (integer)");
    }
    const std::string kind = Arg(argc > 2 ? argv[2] : nullptr, "kind", "amodal");
    const std::string format = Arg(argc > 3 ? argv[3] : nullptr, "format", "rle");
    MaskKind k;
    if (kind == "amodal") {
      k = MaskKind::kAmodal;
    } else if (kind == "visible") {
      k = MaskKind::kVisible;
    } else if (kind == "occluded") {
      k = MaskKind::kOccluded;
    } else {
      Fail("amodal_mask: kind must be 'amodal', 'visible' or 'occluded', got '", kind, "'");
    }
    if (format != "rle" && format != "png") {
      Fail("amodal_mask: format must be 'rle' or 'png', got '", format, "'");
    }
    const CameraSpec camera = Camera(**context, argv[0]);
    const Rle rle = (*context)->Get().Mask(camera, sqlite3_value_int64(argv[1]), k);
    if (format == "rle") {
      const std::string s = RleToString(rle);
      sqlite3_result_text(ctx, s.c_str(), static_cast<int>(s.size()), SQLITE_TRANSIENT);
      return;
    }
    const std::vector<uint8_t> png = EncodeMaskPng(rle);
    sqlite3_result_blob(ctx, png.data(), static_cast<int>(png.size()), SQLITE_TRANSIENT);
  } catch (const std::exception& e) {
    sqlite3_result_error(ctx, e.what(), -1);
  }
}

void DeleteContext(void* p) { delete static_cast<std::shared_ptr<Context>*>(p); }
void DeleteModule(void* p) { delete static_cast<Module*>(p); }

}  // namespace

int RegisterFunctions(sqlite3* db, char** error) {
  static const sqlite3_module module = MakeModule();
  auto ctx = std::make_shared<Context>();
  ctx->host = db;
  for (Table t : {Table::kVisibility, Table::kOcclusion, Table::kSpatialOrder}) {
    const int rc = sqlite3_create_module_v2(db, Name(t), &module, new Module{t, ctx}, DeleteModule);
    if (rc != SQLITE_OK) {
      if (error) *error = sqlite3_mprintf("sg3d: cannot register %s", Name(t));
      return rc;
    }
  }
  for (int n : {2, 3, 4}) {
    const int rc = sqlite3_create_function_v2(db, "amodal_mask", n, SQLITE_UTF8,
                                              new std::shared_ptr<Context>(ctx), AmodalMask,
                                              nullptr, nullptr, DeleteContext);
    if (rc != SQLITE_OK) {
      if (error) *error = sqlite3_mprintf("sg3d: cannot register amodal_mask");
      return rc;
    }
  }
  return SQLITE_OK;
}

}  // namespace sg3d::query

#ifndef SQLITE_CORE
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
