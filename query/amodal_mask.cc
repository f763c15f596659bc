// amodal_mask(camera, object [, kind [, format]]): one object's mask for any camera, as COCO
// RLE text or an 8-bit grey PNG blob (docs/QUERY.md).
//
//   .load build/lib/sg3d
//   SELECT amodal_mask(3, 12);                           -- amodal, RLE
//   SELECT writefile('m.png', amodal_mask(3, 12, 'occluded', 'png'));
#include <png.h>

#include <string>
#include <vector>

#include "query/table_function.h"

namespace sg3d::query {
namespace {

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

std::string TextArg(sqlite3_value* v, const char* what, const char* fallback) {
  if (!v) return fallback;
  if (sqlite3_value_type(v) != SQLITE_TEXT) Fail("amodal_mask: ", what, " must be text");
  return reinterpret_cast<const char*>(sqlite3_value_text(v));
}

void AmodalMask(sqlite3_context* ctx, int argc, sqlite3_value** argv) {
  auto* connection = static_cast<Connection*>(sqlite3_user_data(ctx));
  try {
    if (argc < 2 || argc > 4) Fail("amodal_mask(camera, object[, kind[, format]])");
    if (sqlite3_value_type(argv[1]) != SQLITE_INTEGER) {
      Fail("amodal_mask: object must be an object id (integer)");
    }
    const std::string kind = TextArg(argc > 2 ? argv[2] : nullptr, "kind", "amodal");
    const std::string format = TextArg(argc > 3 ? argv[3] : nullptr, "format", "rle");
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
    const CameraSpec camera = connection->Camera(argv[0]);
    const Rle rle = connection->Query().Mask(camera, sqlite3_value_int64(argv[1]), k);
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

}  // namespace

int RegisterAmodalMask(sqlite3* db, Connection* connection) {
  // Neither SQLITE_DETERMINISTIC nor SQLITE_INNOCUOUS: the result depends on the database's
  // rows, not on the arguments alone, so it must not be frozen into an index, a CHECK or a
  // generated column, and a schema one does not trust must not call it (trusted_schema).
  for (int n : {2, 3, 4}) {
    const int rc = sqlite3_create_function_v2(db, "amodal_mask", n, SQLITE_UTF8, connection,
                                              AmodalMask, nullptr, nullptr, nullptr);
    if (rc != SQLITE_OK) return rc;
  }
  return SQLITE_OK;
}

}  // namespace sg3d::query
