// Changes people make by hand (sg3d set): a node's settable column, checked against its
// vocabulary, or a user attribute (key/value in `attribute`). Column changes are recorded in
// manual_change by the triggers of migration 2, signed with `changed_by`.
#pragma once

#include <cstdint>
#include <string>

#include "db/database.h"

namespace sg3d::db {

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

}  // namespace sg3d::db
