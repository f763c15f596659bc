// Splitting faces off an object by hand (sg3d split, sg3d serve --edit; docs/SERVE.md), and its
// undo. The counterpart of a merge (edits/merge.h): two things the project stage made one. Its
// history is a manual_change row (column 'split', new_value the new object's id) and an
// object_split row with a snapshot from before (migration 8); a rerun of the project stage makes
// the split again on the new object that is the same thing (edits/carry.h).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "db/database.h"
#include "geometry/mesh.h"
#include "raycast/raycast_scene.h"

namespace sg3d::edits {

struct Split {
  int64_t object = 0;
  std::vector<int64_t> faces;  // mesh face ids, each one of the object's
  std::string cls;             // the new object's class; empty: the object's
  std::string changed_by;
};

// One transaction (a savepoint inside another). The faces become a new object, numbered by
// FirstUnusedId, with the object's room, score, views and source and their own box and
// surface area (the object's are made again from what it keeps). Each instance of the object is
// split by what its pixels show: cast from the pose the project stage used (refined where it
// refined it) against `scene` (of `mesh`, the database's), the pixels that see a split face go to
// the new object's instance of that panorama and stage. Returns (change id, new object id).
// Fails naming the object when it does not exist, when no face is given, when a face is not the
// object's, when every face of it is, or for a class outside the vocabulary.
std::pair<int64_t, int64_t> ApplySplit(db::Database& db, const Mesh& mesh,
                                       const RaycastScene& scene, const Split& split);

// Undoes split change `change_id`: the new object's faces and pixels go back, the object's
// instances and measures are as they were, the new object goes (with any user attributes given
// to it since). Recorded as a change (column 'split', old_value the new id). Fails when the split
// is no longer in force, when either object is gone, or when a later merge or split involves
// either (undo that first). Returns the split object's id.
int64_t UndoSplit(db::Database& db, int64_t change_id, const std::string& changed_by);

// The box and surface area of `faces`, written to object `id`, with the room that holds most of
// them (a split's and a reshape's pieces, edits/reshape.h).
void UpdateObjectMeasures(db::Database& db, const Mesh& mesh, int64_t id,
                          const std::vector<uint32_t>& faces);

}  // namespace sg3d::edits
