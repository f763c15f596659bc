-- Migration 12: what each structure face is (docs/MVC.md, "Structure classes"). The project stage
-- classes the mesh's walls, floors and ceilings from the geometry alone (source 'automatic');
-- a synthetic building's truth knows them exactly ('ground_truth'). Views' stuff labels (the
-- panoptic export, docs/EXPORT.md) and "how much wall does this room have" read it. A face with
-- no row is no structure: an object's, furniture's, or clutter.
CREATE TABLE face_structure (
  face_id INTEGER PRIMARY KEY,   -- index into mesh.faces
  class   TEXT NOT NULL CHECK (class IN ('wall', 'floor', 'ceiling', 'door', 'window')),
  source  TEXT NOT NULL CHECK (source IN ('automatic', 'ground_truth'))
);
