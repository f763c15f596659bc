-- Migration 5: one object per thing (docs/MVC.md). Every object says how many panoramas
-- support it; the pieces the project stage's rule kept out of the graph are kept for review with
-- the reason; each panorama's pose as refined against the mesh is stored beside the registered
-- one, and the query layer projects from it.
ALTER TABLE object ADD COLUMN views INTEGER;  -- panoramas whose instance of its class covers it

CREATE TABLE object_candidate (
  id           INTEGER PRIMARY KEY,
  building_id  INTEGER NOT NULL REFERENCES building(id) ON DELETE CASCADE,
  class        TEXT NOT NULL REFERENCES class(name),
  score        REAL,
  views        INTEGER NOT NULL,
  face_count   INTEGER NOT NULL,
  surface_area REAL NOT NULL,       -- m^2
  location_x   REAL, location_y REAL, location_z REAL,  -- axis-aligned box centre, m
  size_x       REAL, size_y     REAL, size_z     REAL,  -- and extents, m
  reason       TEXT NOT NULL        -- why the rule did not make it an object
);

CREATE TABLE camera_pose_refined (
  camera_id        INTEGER PRIMARY KEY REFERENCES camera(id) ON DELETE CASCADE,
  px REAL NOT NULL, py REAL NOT NULL, pz REAL NOT NULL,   -- world_from_camera, as camera's
  qw REAL NOT NULL, qx REAL NOT NULL, qy REAL NOT NULL, qz REAL NOT NULL,
  rotation_deg     REAL NOT NULL,   -- the correction of the registered pose, degrees
  translation_m    REAL NOT NULL,   -- and metres
  agreement_before REAL NOT NULL,   -- share of edge samples whose classes agree, registered
  agreement_after  REAL NOT NULL,   -- and refined
  samples          INTEGER NOT NULL
);
