// The catalogue (docs/CATALOG.md): the graphs of many buildings in one SQLite file, to query
// across buildings. It is an sg3d database whose building, floor, room, object, camera,
// object_pair, room_pair, attribute, stage_run and manual_change tables hold every building's
// rows (ids renumbered, references kept), without meshes, frames, detections or voxels;
// catalog_source says where each building's own database is.
#pragma once

#include <string>
#include <vector>

namespace sg3d {

struct CatalogResult {
  size_t added = 0, replaced = 0;              // buildings
  size_t objects = 0, rooms = 0, cameras = 0;  // in the catalogue after the run
  size_t buildings = 0;
};

// Adds each building database to the catalogue at `out` (created if missing), one transaction
// per building; a database already in it (the same canonical path) has its rows replaced.
// Before writing anything it refuses, with one line naming them: a database of another schema
// version than the catalogue's (or of each other), one without exactly one building, one that
// is not sg3d's, a catalogue given as a building, and `out` when it is a building's database.
CatalogResult AddToCatalog(const std::string& out, const std::vector<std::string>& databases);

// True if the database holds a catalogue (its catalog_source table).
bool IsCatalog(const std::string& path);

}  // namespace sg3d
