#include "edits/edit.h"

#include <vector>

#include "sql/edit_sql.h"
#include "util/error.h"

namespace sg3d::edits {

using db::Statement;
using db::Transaction;

namespace {

struct Column {
  const char* node_type;
  const char* column;
  std::string_view update;
  std::string_view vocabulary;  // empty: free text
  const char* vocabulary_name;
};

const std::vector<Column>& Columns() {
  static const std::vector<Column> columns = {
      {"building", "name", sql::kSetBuildingName, {}, nullptr},
      {"building", "function", sql::kSetBuildingFunction, {}, nullptr},
      {"room", "scene_category", sql::kSetRoomSceneCategory, sql::kVocabularySceneCategory,
       "scene category"},
      {"room", "name", sql::kSetRoomName, {}, nullptr},
      {"object", "class", sql::kSetObjectClass, sql::kVocabularyClass, "COCO class"},
      {"object", "material", sql::kSetObjectMaterial, sql::kVocabularyMaterial, "material"},
      {"object", "visual_texture", sql::kSetObjectVisualTexture, sql::kVocabularyVisualTexture,
       "visual texture"},
      {"object", "tactile_texture", sql::kSetObjectTactileTexture, sql::kVocabularyTactileTexture,
       "tactile texture"},
      {"object", "review", sql::kSetObjectReview, sql::kVocabularyReview, "verdict"},
  };
  return columns;
}

std::string_view ExistsSql(const std::string& node_type) {
  if (node_type == "building") return sql::kNodeExistsBuilding;
  if (node_type == "room") return sql::kNodeExistsRoom;
  if (node_type == "object") return sql::kNodeExistsObject;
  if (node_type == "camera") return sql::kNodeExistsCamera;
  if (node_type == "floor") return sql::kNodeExistsFloor;
  Fail("set: unknown node type '", node_type,
       "' (expected building, room, object, camera or floor)");
}

}  // namespace

std::string SettableColumns(const std::string& node_type) {
  std::string out;
  for (const Column& c : Columns()) {
    if (node_type == c.node_type) out += (out.empty() ? "" : ", ") + std::string(c.column);
  }
  return out.empty() ? "none" : out;
}

void ApplyEdit(Database& db, const Edit& e) {
  // The write lock first, then every read: a read statement left open before BEGIN IMMEDIATE
  // holds a snapshot that, once another process commits, can never become a write
  // transaction, so SQLite answers SQLITE_BUSY at once instead of waiting its busy timeout
  // (concurrent sg3d set lost edits within milliseconds).
  const std::string_view exists_sql = ExistsSql(e.node_type);
  Transaction txn(db);
  {
    Statement exists = db.Prepare(exists_sql);
    exists.BindAll(e.id);
    if (!exists.Step()) Fail(db.path(), ": no ", e.node_type, " with id ", e.id);
  }
  if (e.user_attribute) {
    if (e.key.empty()) Fail("set: the attribute key is empty");
    db.Prepare(sql::kSetUserAttribute)
        .Run(e.node_type, e.id, e.key, e.value, e.changed_by.empty() ? "manual" : e.changed_by);
    txn.Commit();
    return;
  }
  const Column* column = nullptr;
  for (const Column& c : Columns()) {
    if (e.node_type == c.node_type && e.key == c.column) column = &c;
  }
  if (!column) {
    Fail("set: ", e.node_type, " has no settable column '", e.key,
         "' (settable: ", SettableColumns(e.node_type), "; use --attribute for a key of your own)");
  }
  if (!column->vocabulary.empty() && !e.clear) {
    std::vector<std::string> names;
    Statement v = db.Prepare(column->vocabulary);
    bool known = false;
    while (v.Step()) {
      names.push_back(v.Text(0));
      known = known || names.back() == e.value;
    }
    if (!known) {
      std::string list;
      for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
      Fail("set: ", e.node_type, " ", e.id, " ", e.key, ": '", e.value, "' is not a ",
           column->vocabulary_name, " (expected one of: ", list, ")");
    }
  }
  Statement last = db.Prepare(sql::kLastManualChange);
  last.Step();
  const int64_t before = last.Int(0);
  last.Reset();
  if (e.clear) {
    db.Prepare(column->update).Run(e.id, std::nullopt);
  } else {
    db.Prepare(column->update).Run(e.id, e.value);
  }
  if (!e.changed_by.empty()) db.Prepare(sql::kSignManualChanges).Run(e.changed_by, before);
  txn.Commit();
}

int64_t FirstUnusedId(Database& db, const std::string& node_type) {
  SG3D_CHECK(node_type == "object" || node_type == "room", "no ids of ", node_type);
  Statement s =
      db.Prepare(node_type == "object" ? sql::kFirstUnusedObjectId : sql::kFirstUnusedRoomId);
  SG3D_CHECK(s.Step(), "no id");
  return s.Int(0);
}

std::pair<std::string, int64_t> UndoEdit(Database& db, int64_t change_id,
                                         const std::string& changed_by) {
  Statement c = db.Prepare(sql::kSelectManualChange);
  c.BindAll(change_id);
  if (!c.Step()) Fail("undo: no change ", change_id);
  Edit e;
  e.node_type = c.Text(0);
  e.id = c.Int(1);
  e.key = c.Text(2);
  e.clear = c.IsNull(3);
  if (!e.clear) e.value = c.Text(3);
  c.Reset();
  // Latest first, as merges and splits: undoing an earlier change would take back the later
  // one too, without a word.
  Statement later = db.Prepare(sql::kLaterManualChange);
  later.BindAll(e.node_type, e.id, e.key, change_id);
  if (later.Step()) {
    Fail("undo: change ", change_id, " (", e.node_type, " ", e.id, " ", e.key,
         ") was changed again by change ", later.Int(0),
         later.Text(1).empty() ? std::string() : " (" + later.Text(1) + ")",
         ": undo that first");
  }
  later.Reset();
  // A verdict taken back to none is spelt as sg3d set spells it.
  if (e.clear && e.key == "review") e.value = "unreviewed", e.clear = false;
  e.changed_by = changed_by;
  ApplyEdit(db, e);
  return {e.node_type, e.id};
}

}  // namespace sg3d::edits
