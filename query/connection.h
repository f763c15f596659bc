// What the query layer's SQL functions share on one connection: the host connection, wrapped
// (db::Database::Borrow, never reopened), and the SceneQuery that reads through it, built on
// first use. Works on files, read-only files and :memory: databases alike.
#pragma once

#include <memory>
#include <optional>

#include "db/database.h"
#include "query/camera_spec.h"
#include "query/scene_query.h"
#include "query/sqlite_api.h"

namespace sg3d::query {

class Connection {
 public:
  explicit Connection(sqlite3* host) : host_(host) {}
  SceneQuery& Query();
  // A camera argument: a stored camera's id (an integer, or text of digits), its name (other
  // text that does not start with '{') or camera JSON.
  // Fails naming what was expected.
  CameraSpec Camera(sqlite3_value* value);

 private:
  // Fails on a catalogue (sg3d catalog), which holds no meshes, naming the building's database.
  void RefuseCatalog(sqlite3_value* value);
  db::Database& Db();  // the host connection, wrapped on first use
  std::optional<int> is_catalog_;  // known after the first camera
  sqlite3* host_;
  std::unique_ptr<db::Database> db_;
  std::unique_ptr<SceneQuery> query_;
};

}  // namespace sg3d::query
