// Changes people make by hand (sg3d set): a node's settable column, checked against its
// vocabulary, or a user attribute (key/value in `attribute`). Column changes are recorded in
// manual_change by the triggers of migration 2, signed with `changed_by`.
#pragma once

#include <cstdint>
#include <string>
#include <utility>

#include "db/database.h"

namespace sg3d::edits {

using db::Database;

struct Edit {
  std::string node_type;  // building, room, object (columns); also camera, floor (attributes)
  int64_t id = 0;
  std::string key;  // a settable column, or any key with `user_attribute`
  std::string value;
  bool user_attribute = false;
  std::string changed_by;  // who: recorded with the change
  bool clear = false;      // set the column to NULL (unknown; undoing a change from NULL)
};

// The settable columns of a node type, e.g. "scene_category, name" for rooms.
std::string SettableColumns(const std::string& node_type);

// One transaction; fails naming the node, the key and what was expected.
void ApplyEdit(Database& db, const Edit& edit);

// The first object (room) id above every one in the table or named by people's changes, user
// attributes or merges. A stage that replaces its nodes numbers the new ones from here, read
// before it clears the old: ids then only grow, and a new node never shows an old one's history.
int64_t FirstUnusedId(Database& db, const std::string& node_type);

// Undoes column change `change_id` of manual_change: the column takes back the value it had
// before that change, itself recorded as a change (signed `changed_by`). Fails naming the
// change when there is none, and when a later change of the same node's column exists (undo
// that first: latest first, as merges and splits). Merges are undone by edits/merge.h
// UndoMerge. Returns the node's type and id.
std::pair<std::string, int64_t> UndoEdit(Database& db, int64_t change_id,
                                         const std::string& changed_by);

}  // namespace sg3d::edits
