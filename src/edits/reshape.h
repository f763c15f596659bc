// A person's own mask for an object, and an object the pipeline missed (sg3d reshape, sg3d serve
// --edit; docs/SERVE.md, "Drawing masks and adding objects"), and their undo. The paper's
// verification (§3.5): a mask drawn on a view is projected back onto the mesh. Its history is a
// manual_change row (column 'mask' for a reshaped object, 'add' for a new one) and an
// object_reshape row with a snapshot from before (migration 13); a rerun of the project stage
// makes it again on the new object that is the same thing (edits/carry.h).
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "db/database.h"
#include "geometry/camera.h"
#include "geometry/mesh.h"
#include "raycast/raycast_scene.h"

namespace sg3d::edits {

struct Reshape {
  int64_t object = 0;           // the object whose faces change; 0: a new object
  std::string cls;              // a new object's class (COCO); ignored for an existing one
  std::vector<int64_t> add;     // faces that become the object's, from whichever object held them
  std::vector<int64_t> remove;  // faces of the object's that become no object's
  std::string changed_by;
};

// What a mask drawn on a view says of the faces. The view is a camera posed `world_from_camera`
// with `model`; `mask` is 1 on the drawn pixels (row-major, the model's size). A face the view
// sees is the object's when the mask covers at least half of the pixels whose centre ray first
// hits it; a face no pixel centre hits (smaller than a pixel) is decided by the pixel its
// centroid projects to, when the centroid lies within 2 cm (or 1 %) of that pixel's first hit.
// `held[f]` is non-zero for the object's faces now: `add` are faces the mask makes the object's
// that it does not hold, `remove` its faces the view sees that the mask leaves out. Faces the
// view does not see stay as they are.
// The faces of an object, by id (face_segment).
std::vector<uint32_t> ObjectFaces(db::Database& db, int64_t object);

struct MaskFaces {
  std::vector<int64_t> add, remove;
};
MaskFaces FacesOfMask(const Mesh& mesh, const RaycastScene& scene, const Pose& world_from_camera,
                      const PinholeModel& model, const std::vector<uint8_t>& mask,
                      const std::vector<char>& held);

// One transaction (a savepoint inside another). The added faces become the object's (a new object,
// numbered by FirstUnusedId, of class `cls`, source 'manual', score 1, accepted, in the room
// holding most of its faces), the removed ones no object's. Each object whose faces changed gets
// its box and surface area from its faces, and its instances of stage 'project' are cast again (the
// back-projection of its faces, as the project stage makes them) in every camera that sees a
// changed face (one whose centroid a ray from the camera's centre reaches), from the pose the
// project stage used. Instances of other stages (the detector's evidence) stay. A new object's
// views are the cameras with such an instance. Returns (change id, object id).
// Fails naming the object when it does not exist, for a new object without a class or with one
// outside the vocabulary, a face outside the mesh, a removed face that is not the object's, when
// nothing changes, when the object would keep no face (reject it instead) or another object
// would lose every face (merge them instead).
std::pair<int64_t, int64_t> ApplyReshape(db::Database& db, const Mesh& mesh,
                                         const RaycastScene& scene, const Reshape& reshape);

// Undoes reshape change `change_id`: every face goes back to the object that held it, the
// objects' instances and measures are as they were, an added object goes (with any user
// attributes given to it since). Recorded as a change (same column, new_value NULL). Fails when
// the change is no longer in force, when an object it changed is gone, or when a later merge,
// split or reshape involves one of them (undo that first). Returns the object's id.
int64_t UndoReshape(db::Database& db, int64_t change_id, const std::string& changed_by);

// The reshapes in force, as a rerun of the project stage sees them (edits/carry.h).
struct ReshapeRecord {
  int64_t change_id = 0;
  int64_t object = 0;
  std::string changed_by;
  bool added = false;
  std::string cls;                   // the object's class when it was made or reshaped
  std::vector<int64_t> faces;        // the object's faces before (none for an added one)
  std::vector<int64_t> add, remove;  // what the change did
};
std::vector<ReshapeRecord> ReadReshapes(db::Database& db);

// People's drawn masks and added objects across a rerun of the project stage, which deletes its
// automatic objects (not the added ones, source 'manual') and labels the faces anew:
//
//   edits::ReshapeCarrier reshapes(db);  // before scope.ClearOutputs()
//   ... the new objects written, carrier.Finish(&ids) ...
//   reshapes.Finish(mesh);
//
// Finish gives an added object back every face it held that a new object took (a new object
// left with none goes), casts the added objects' instances again, and makes each drawn mask of
// a deleted object again on the new object that is the same thing as the object's faces before
// the mask (util/majority.h SameThings), as a new change signed "<who> (carried over)" that
// replaces the old one; masks that match no new object are dropped. An added object's own
// change stays in force; undoing it after a rerun frees its faces (the objects that held them
// before are gone). An added object a re-ingest of the same mesh deleted is added again from
// its faces, the same way. Returns the masks and objects made again.
class ReshapeCarrier {
 public:
  explicit ReshapeCarrier(db::Database& db);
  size_t Finish(const Mesh& mesh);

 private:
  db::Database& db_;
  std::vector<std::pair<int64_t, int64_t>> manual_faces_;  // (face, added object) before
  std::vector<ReshapeRecord> records_;
};

}  // namespace sg3d::edits
