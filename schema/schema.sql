-- The current full schema (version 8). Must equal the result of applying migrations/ in order;
-- tests/db_test.cc checks that it does.
-- Units: metres, square metres, cubic metres, degrees; world frame right-handed, z up.
-- Poses are world_from_camera: position (px, py, pz) and unit quaternion (qw, qx, qy, qz),
-- camera axes x right, y down, z forward. NULL means unknown or unset, never 0.
-- Masks are COCO compressed RLE strings (column-major, starting with a run of zeros).

-- The file's identity: application_id 0x53473344 ("SG3D"), refused by sg3d when different.
PRAGMA application_id = 1397175108;

-- Vocabularies -------------------------------------------------------------------------------

-- The 80 COCO classes: id is the COCO category id, idx the contiguous 0..79 index that
-- detectors use.
CREATE TABLE class (
  id            INTEGER PRIMARY KEY,
  idx           INTEGER NOT NULL UNIQUE CHECK (idx BETWEEN 0 AND 79),
  name          TEXT NOT NULL UNIQUE,
  supercategory TEXT NOT NULL
);

-- Action affordances per class (official 3D Scene Graph dictionaries).
CREATE TABLE class_affordance (
  class      TEXT NOT NULL REFERENCES class(name),
  affordance TEXT NOT NULL,
  PRIMARY KEY (class, affordance)
) WITHOUT ROWID;

CREATE TABLE scene_category (name TEXT PRIMARY KEY) WITHOUT ROWID;
CREATE TABLE material       (name TEXT PRIMARY KEY) WITHOUT ROWID;
CREATE TABLE visual_texture (name TEXT PRIMARY KEY) WITHOUT ROWID;
CREATE TABLE tactile_texture(name TEXT PRIMARY KEY) WITHOUT ROWID;

-- Nodes --------------------------------------------------------------------------------------

CREATE TABLE building (
  id          INTEGER PRIMARY KEY,
  name        TEXT NOT NULL,
  function    TEXT,              -- e.g. residential; NULL until set or inferred
  num_floors  INTEGER,
  floor_area  REAL,              -- m^2
  center_x    REAL, center_y REAL, center_z REAL,   -- reference centre, world m
  size_x      REAL, size_y   REAL, size_z   REAL,   -- axis-aligned extents, m
  volume      REAL,              -- m^3
  source_path TEXT,              -- scan folder it was ingested from
  scan_checksum TEXT             -- FNV-1a 64 of scan.json
, source_format TEXT NOT NULL DEFAULT 'native');  -- the reader: native, gibson, ... (migration 6)

CREATE TABLE floor (
  id          INTEGER PRIMARY KEY,
  building_id INTEGER NOT NULL REFERENCES building(id) ON DELETE CASCADE,
  number      INTEGER NOT NULL,  -- 0 = lowest storey
  z_floor     REAL,              -- height of the walking surface, m
  z_ceiling   REAL,              -- height of the ceiling, m
  UNIQUE (building_id, number)
);

CREATE TABLE room (
  id              INTEGER PRIMARY KEY,
  building_id     INTEGER NOT NULL REFERENCES building(id) ON DELETE CASCADE,
  floor_id        INTEGER REFERENCES floor(id) ON DELETE SET NULL,
  name            TEXT,
  scene_category  TEXT REFERENCES scene_category(name),
  scene_category_confidence REAL CHECK (scene_category_confidence BETWEEN 0 AND 1),
  scene_category_source TEXT CHECK (scene_category_source IN
                          ('inferred', 'manual', 'scan', 'ground_truth')),
  source          TEXT NOT NULL DEFAULT 'automatic'
                    CHECK (source IN ('automatic', 'scan', 'ground_truth', 'manual')),
  floor_area      REAL,
  location_x      REAL, location_y REAL, location_z REAL,
  size_x          REAL, size_y     REAL, size_z     REAL,
  volume          REAL,
  voxel_count     INTEGER
);
CREATE INDEX room_building ON room(building_id);

CREATE TABLE object (
  id            INTEGER PRIMARY KEY,
  building_id   INTEGER NOT NULL REFERENCES building(id) ON DELETE CASCADE,
  room_id       INTEGER REFERENCES room(id) ON DELETE SET NULL,  -- parent space (O,R)
  class         TEXT NOT NULL REFERENCES class(name),
  score         REAL CHECK (score BETWEEN 0 AND 1),
  source        TEXT NOT NULL DEFAULT 'automatic'
                  CHECK (source IN ('automatic', 'ground_truth', 'manual', 'import')),
  -- Axis-aligned box of the object's surface: centre (location) and extents (size), m.
  location_x    REAL, location_y REAL, location_z REAL,
  size_x        REAL, size_y     REAL, size_z     REAL,
  -- Oriented box: centre, extents along its own axes, rotation world_from_box.
  obb_center_x  REAL, obb_center_y REAL, obb_center_z REAL,
  obb_size_x    REAL, obb_size_y   REAL, obb_size_z   REAL,
  obb_qw        REAL, obb_qx       REAL, obb_qy       REAL, obb_qz REAL,
  volume        REAL,              -- m^3, 3D convex hull
  floor_area    REAL,              -- m^2, 2D convex hull of the footprint
  surface_area  REAL,              -- m^2, surface coverage (sum of face areas)
  voxel_count   INTEGER,           -- voxels of the building grid its surface touches
  material        TEXT REFERENCES material(name),
  visual_texture  TEXT REFERENCES visual_texture(name),
  tactile_texture TEXT REFERENCES tactile_texture(name)
, views INTEGER, review TEXT CHECK (review IN ('accepted', 'rejected')), verified_at TEXT);
-- views: panoramas whose instance of its class covers it (migration 5); review: a person's
-- verdict, 'accepted' or 'rejected' (NULL: not reviewed), verified_at: when (migration 7).
CREATE INDEX object_room ON object(room_id);
CREATE INDEX object_class ON object(class);

CREATE TABLE camera (
  id          INTEGER PRIMARY KEY,
  building_id INTEGER NOT NULL REFERENCES building(id) ON DELETE CASCADE,
  room_id     INTEGER REFERENCES room(id) ON DELETE SET NULL,  -- parent space (C,R)
  name        TEXT NOT NULL,
  modality    TEXT NOT NULL DEFAULT 'rgb',
  projection  TEXT NOT NULL CHECK (projection IN ('equirectangular', 'pinhole')),
  width       INTEGER NOT NULL CHECK (width > 0),
  height      INTEGER NOT NULL CHECK (height > 0),
  fx REAL, fy REAL, cx REAL, cy REAL,   -- pinhole intrinsics in pixels; NULL for panoramas
  fov_h       REAL NOT NULL,            -- horizontal field of view, degrees
  fov_v       REAL NOT NULL,            -- vertical field of view, degrees
  px REAL NOT NULL, py REAL NOT NULL, pz REAL NOT NULL,
  qw REAL NOT NULL, qx REAL NOT NULL, qy REAL NOT NULL, qz REAL NOT NULL,
  image_path     TEXT,                  -- absolute path of the image when ingested
  image_checksum TEXT, k1 REAL, k2 REAL, p1 REAL, p2 REAL, k3 REAL, depth_path TEXT,                  -- FNV-1a 64 of the image file, hex
  UNIQUE (building_id, name)
);
-- k1 k2 p1 p2 k3: a pinhole camera's lens distortion, OpenCV's model (migration 11); NULL:
-- none.
-- depth_path: a posed RGB-D frame's depth image (migration 14): 16-bit PNG, millimetres along
-- the camera's z, 0 where the sensor has none; NULL: none.

-- Geometry -----------------------------------------------------------------------------------

-- The building's triangle mesh. vertices: vertex_count × 3 float32 little-endian (x, y, z,
-- world m); faces: face_count × 3 uint32 little-endian vertex indices; vertex_colors:
-- vertex_count × 3 uint8 (r, g, b) or NULL. checksum: FNV-1a 64 of vertices then faces.
CREATE TABLE mesh (
  id            INTEGER PRIMARY KEY,
  building_id   INTEGER NOT NULL UNIQUE REFERENCES building(id) ON DELETE CASCADE,
  vertex_count  INTEGER NOT NULL CHECK (vertex_count >= 0),
  face_count    INTEGER NOT NULL CHECK (face_count >= 0),
  vertices      BLOB NOT NULL,
  faces         BLOB NOT NULL,
  vertex_colors BLOB,
  checksum      TEXT NOT NULL,
  source_path   TEXT
);

-- The mesh segmentation: the object and room each face belongs to (NULL: none).
CREATE TABLE face_segment (
  face_id   INTEGER PRIMARY KEY,   -- index into mesh.faces
  object_id INTEGER REFERENCES object(id) ON DELETE SET NULL,
  room_id   INTEGER REFERENCES room(id) ON DELETE SET NULL
);
CREATE INDEX face_segment_object ON face_segment(object_id);
CREATE INDEX face_segment_room ON face_segment(room_id);

-- What each structure face is (migration 12): the project stage's classes from the geometry
-- ('automatic': floors, ceilings, walls) or a synthetic building's truth ('ground_truth'). No
-- row: no structure.
CREATE TABLE face_structure (
  face_id INTEGER PRIMARY KEY,   -- index into mesh.faces
  class   TEXT NOT NULL CHECK (class IN ('wall', 'floor', 'ceiling', 'door', 'window')),
  source  TEXT NOT NULL CHECK (source IN ('automatic', 'ground_truth'))
);

-- Provenance of framing and multi-view consistency -------------------------------------------

-- A rectilinear frame sampled from a panorama (docs/CONVENTIONS.md): square size×size pixels.
CREATE TABLE frame (
  id        INTEGER PRIMARY KEY,
  camera_id INTEGER NOT NULL REFERENCES camera(id) ON DELETE CASCADE,
  frame_set TEXT NOT NULL,          -- paper225, cube6, custom
  name      TEXT NOT NULL UNIQUE,   -- file name on export, key for imported detections
  yaw       REAL NOT NULL,          -- degrees, longitude the frame looks at
  pitch     REAL NOT NULL,          -- degrees, > 0 looks up
  fov       REAL NOT NULL,          -- degrees, horizontal = vertical
  size      INTEGER NOT NULL CHECK (size > 0)
, tile_x INTEGER, tile_y INTEGER, tile_width INTEGER, tile_height INTEGER);
-- tile_*: a frame of a pinhole camera is this sub-image of the camera's own image, in its
-- pixels (migration 11); NULL for a frame sampled from a panorama.
CREATE INDEX frame_camera ON frame(camera_id);

-- Pieces the project stage kept out of the graph, and refined panorama poses (migration 5).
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

CREATE TABLE pano_instance (
  id        INTEGER PRIMARY KEY,
  camera_id INTEGER NOT NULL REFERENCES camera(id) ON DELETE CASCADE,
  stage     TEXT NOT NULL CHECK (stage IN ('aggregate', 'project', 'ground_truth')),
  class     TEXT NOT NULL REFERENCES class(name),
  score     REAL,                   -- ranking score for AP (docs/ of the producing stage)
  area      INTEGER NOT NULL,       -- pixels
  bbox_x INTEGER, bbox_y INTEGER, bbox_w INTEGER, bbox_h INTEGER,  -- panorama pixels
  mask_rle  TEXT NOT NULL,          -- COCO compressed RLE over the panorama (height × width)
  object_id INTEGER REFERENCES object(id) ON DELETE SET NULL
);
CREATE INDEX pano_instance_camera ON pano_instance(camera_id, stage);
CREATE INDEX pano_instance_object ON pano_instance(object_id);

CREATE TABLE detection (
  id          INTEGER PRIMARY KEY,
  frame_id    INTEGER NOT NULL REFERENCES frame(id) ON DELETE CASCADE,
  detector    TEXT NOT NULL,          -- oracle (simulated), import:FILE, centernet
  class       TEXT NOT NULL REFERENCES class(name),
  score       REAL NOT NULL CHECK (score BETWEEN 0 AND 1),
  bbox_x REAL NOT NULL, bbox_y REAL NOT NULL, bbox_w REAL NOT NULL, bbox_h REAL NOT NULL,
  mask_rle    TEXT,                   -- COCO compressed RLE over the frame; NULL: box only
  weight      REAL,                   -- aggregation weight
  final_class TEXT REFERENCES class(name),   -- after relabelling by prevalence
  pano_instance_id INTEGER REFERENCES pano_instance(id) ON DELETE SET NULL
);
CREATE INDEX detection_frame ON detection(frame_id);

-- Dense camera-independent relationships -----------------------------------------------------

-- One row per unordered pair, a < b. Ratios are a / b.
CREATE TABLE object_pair (
  object_a          INTEGER NOT NULL REFERENCES object(id) ON DELETE CASCADE,
  object_b          INTEGER NOT NULL REFERENCES object(id) ON DELETE CASCADE,
  same_room_id      INTEGER REFERENCES room(id) ON DELETE SET NULL,  -- NULL: different rooms
  volume_ratio      REAL,
  size_x_ratio      REAL, size_y_ratio REAL, size_z_ratio REAL,
  floor_area_ratio  REAL,
  surface_distance  REAL, support TEXT CHECK (support IN ('a_on_b', 'b_on_a')), support_gap REAL, containment TEXT CHECK (containment IN ('a_in_b', 'b_in_a')),             -- minimum distance between the surfaces, m
  PRIMARY KEY (object_a, object_b),
  CHECK (object_a < object_b)
) WITHOUT ROWID;

-- Both directions of object_pair, subject first, ratios subject / object (migrations 9, 10).
CREATE VIEW object_relation AS
SELECT object_a AS subject, object_b AS object, same_room_id, same_room_id IS NOT NULL AS same_room,
       surface_distance, volume_ratio, size_x_ratio, size_y_ratio, size_z_ratio,
       floor_area_ratio, support IS 'a_on_b' AS on_object, support IS 'b_on_a' AS supports,
       support_gap, containment IS 'a_in_b' AS inside, containment IS 'b_in_a' AS contains
FROM object_pair
UNION ALL
SELECT object_b, object_a, same_room_id, same_room_id IS NOT NULL, surface_distance,
       1.0 / volume_ratio, 1.0 / size_x_ratio, 1.0 / size_y_ratio, 1.0 / size_z_ratio,
       1.0 / floor_area_ratio, support IS 'b_on_a', support IS 'a_on_b', support_gap,
       containment IS 'b_in_a', containment IS 'a_in_b'
FROM object_pair;

-- The camera-independent relations as (subject, predicate, object, value) triples, both
-- directions: what spatial_relation(camera) adds to the camera's own predicates.
CREATE VIEW object_predicate AS
SELECT subject, 'in same room' AS predicate, object, same_room_id AS value
  FROM object_relation WHERE same_room
UNION ALL
SELECT subject, 'larger than', object, volume_ratio FROM object_relation WHERE volume_ratio > 1
UNION ALL
SELECT subject, 'smaller than', object, volume_ratio FROM object_relation WHERE volume_ratio < 1
UNION ALL
SELECT subject, 'on', object, support_gap FROM object_relation WHERE on_object
UNION ALL
SELECT subject, 'supports', object, support_gap FROM object_relation WHERE supports
UNION ALL
SELECT subject, 'inside', object, NULL FROM object_relation WHERE inside
UNION ALL
SELECT subject, 'contains', object, NULL FROM object_relation WHERE contains;

-- Axis-aligned boxes of the objects' and rooms' faces, world frame, m (the relations stage).
-- R*Tree stores 32-bit floats rounded outward, so a box never shrinks.
CREATE VIRTUAL TABLE object_box USING rtree(id, min_x, max_x, min_y, max_y, min_z, max_z);
CREATE VIRTUAL TABLE room_box USING rtree(id, min_x, max_x, min_y, max_y, min_z, max_z);

CREATE TABLE room_pair (
  room_a            INTEGER NOT NULL REFERENCES room(id) ON DELETE CASCADE,
  room_b            INTEGER NOT NULL REFERENCES room(id) ON DELETE CASCADE,
  volume_ratio      REAL,
  size_x_ratio      REAL, size_y_ratio REAL, size_z_ratio REAL,
  floor_area_ratio  REAL,
  PRIMARY KEY (room_a, room_b),
  CHECK (room_a < room_b)
) WITHOUT ROWID;

-- Both directions of the symmetric relationships, under their names.
CREATE VIEW same_parent_room AS
  SELECT object_a AS object_id, object_b AS other_id, same_room_id AS room_id
    FROM object_pair WHERE same_room_id IS NOT NULL
  UNION ALL
  SELECT object_b, object_a, same_room_id FROM object_pair WHERE same_room_id IS NOT NULL;

CREATE VIEW relative_magnitude AS
  SELECT object_a AS object_id, object_b AS other_id, volume_ratio, size_x_ratio,
         size_y_ratio, size_z_ratio, floor_area_ratio,
         CASE WHEN volume_ratio < 1 THEN 'smaller' WHEN volume_ratio > 1 THEN 'larger'
              WHEN volume_ratio = 1 THEN 'equal' END AS relation
    FROM object_pair
  UNION ALL
  SELECT object_b, object_a, 1.0 / volume_ratio, 1.0 / size_x_ratio, 1.0 / size_y_ratio,
         1.0 / size_z_ratio, 1.0 / floor_area_ratio,
         CASE WHEN volume_ratio > 1 THEN 'smaller' WHEN volume_ratio < 1 THEN 'larger'
              WHEN volume_ratio = 1 THEN 'equal' END
    FROM object_pair;

CREATE VIEW room_relative_magnitude AS
  SELECT room_a AS room_id, room_b AS other_id, volume_ratio, size_x_ratio, size_y_ratio,
         size_z_ratio, floor_area_ratio,
         CASE WHEN volume_ratio < 1 THEN 'smaller' WHEN volume_ratio > 1 THEN 'larger'
              WHEN volume_ratio = 1 THEN 'equal' END AS relation
    FROM room_pair
  UNION ALL
  SELECT room_b, room_a, 1.0 / volume_ratio, 1.0 / size_x_ratio, 1.0 / size_y_ratio,
         1.0 / size_z_ratio, 1.0 / floor_area_ratio,
         CASE WHEN volume_ratio > 1 THEN 'smaller' WHEN volume_ratio < 1 THEN 'larger'
              WHEN volume_ratio = 1 THEN 'equal' END
    FROM room_pair;

-- Provenance and extension ------------------------------------------------------------------

-- One row per completed stage run. A stage that fails rolls back and leaves no row.
CREATE TABLE stage_run (
  id               INTEGER PRIMARY KEY,
  stage            TEXT NOT NULL,     -- ingest, frame, detect, aggregate, project, rooms, ...
  parameters       TEXT NOT NULL,     -- JSON object of the stage's options
  software_version TEXT NOT NULL,
  started_at       TEXT NOT NULL,     -- UTC, ISO 8601
  finished_at      TEXT NOT NULL,
  rows_written     INTEGER,
  message          TEXT
, cleared_by INTEGER REFERENCES stage_run(id));  -- the run that cleared this run's rows (migration 4)

-- User-defined attributes on any node, without recompiling.
CREATE TABLE attribute (
  id         INTEGER PRIMARY KEY,
  node_type  TEXT NOT NULL CHECK (node_type IN ('building', 'floor', 'room', 'object', 'camera')),
  node_id    INTEGER NOT NULL,
  key        TEXT NOT NULL,
  value,                              -- any SQLite type
  source     TEXT NOT NULL DEFAULT 'manual',  -- who or what set it
  created_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now')),
  UNIQUE (node_type, node_id, key)
);

-- Manual changes to automatic results (sg3d set, verification), for provenance.
CREATE TABLE manual_change (
  id         INTEGER PRIMARY KEY,
  table_name TEXT NOT NULL,
  row_id     INTEGER NOT NULL,
  column     TEXT NOT NULL,
  old_value,
  new_value,
  changed_by TEXT,
  changed_at TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now'))
);

-- Vocabulary contents ----------------------------------------------------------------------

INSERT INTO class (id, idx, name, supercategory) VALUES
 (1,0,'person','person'),(2,1,'bicycle','vehicle'),(3,2,'car','vehicle'),
 (4,3,'motorcycle','vehicle'),(5,4,'airplane','vehicle'),(6,5,'bus','vehicle'),
 (7,6,'train','vehicle'),(8,7,'truck','vehicle'),(9,8,'boat','vehicle'),
 (10,9,'traffic light','outdoor'),(11,10,'fire hydrant','outdoor'),(13,11,'stop sign','outdoor'),
 (14,12,'parking meter','outdoor'),(15,13,'bench','outdoor'),(16,14,'bird','animal'),
 (17,15,'cat','animal'),(18,16,'dog','animal'),(19,17,'horse','animal'),(20,18,'sheep','animal'),
 (21,19,'cow','animal'),(22,20,'elephant','animal'),(23,21,'bear','animal'),
 (24,22,'zebra','animal'),(25,23,'giraffe','animal'),(27,24,'backpack','accessory'),
 (28,25,'umbrella','accessory'),(31,26,'handbag','accessory'),(32,27,'tie','accessory'),
 (33,28,'suitcase','accessory'),(34,29,'frisbee','sports'),(35,30,'skis','sports'),
 (36,31,'snowboard','sports'),(37,32,'sports ball','sports'),(38,33,'kite','sports'),
 (39,34,'baseball bat','sports'),(40,35,'baseball glove','sports'),(41,36,'skateboard','sports'),
 (42,37,'surfboard','sports'),(43,38,'tennis racket','sports'),(44,39,'bottle','kitchen'),
 (46,40,'wine glass','kitchen'),(47,41,'cup','kitchen'),(48,42,'fork','kitchen'),
 (49,43,'knife','kitchen'),(50,44,'spoon','kitchen'),(51,45,'bowl','kitchen'),
 (52,46,'banana','food'),(53,47,'apple','food'),(54,48,'sandwich','food'),(55,49,'orange','food'),
 (56,50,'broccoli','food'),(57,51,'carrot','food'),(58,52,'hot dog','food'),(59,53,'pizza','food'),
 (60,54,'donut','food'),(61,55,'cake','food'),(62,56,'chair','furniture'),
 (63,57,'couch','furniture'),(64,58,'potted plant','furniture'),(65,59,'bed','furniture'),
 (67,60,'dining table','furniture'),(70,61,'toilet','furniture'),(72,62,'tv','electronic'),
 (73,63,'laptop','electronic'),(74,64,'mouse','electronic'),(75,65,'remote','electronic'),
 (76,66,'keyboard','electronic'),(77,67,'cell phone','electronic'),
 (78,68,'microwave','appliance'),(79,69,'oven','appliance'),(80,70,'toaster','appliance'),
 (81,71,'sink','appliance'),(82,72,'refrigerator','appliance'),(84,73,'book','indoor'),
 (85,74,'clock','indoor'),(86,75,'vase','indoor'),(87,76,'scissors','indoor'),
 (88,77,'teddy bear','indoor'),(89,78,'hair drier','indoor'),(90,79,'toothbrush','indoor');

INSERT INTO scene_category (name) VALUES
 ('bathroom'),('bedroom'),('childs_room'),('closet'),('corridor'),('dining_room'),
 ('empty_room'),('exercise_room'),('garage'),('home_office'),('kitchen'),('living_room'),
 ('lobby'),('pantry_room'),('playroom'),('staircase'),('storage_room'),('television_room'),
 ('utility_room');

INSERT INTO material (name) VALUES
 ('ceramic'),('fabric'),('foliage'),('food'),('glass'),('leather'),('metal'),('mirror'),
 ('other'),('paper'),('plastic'),('polished stone'),('stone'),('wood');

INSERT INTO visual_texture (name) VALUES
 ('blotchy'),('chequered'),('crosshatched'),('dotted'),('grid'),('interlaced'),('lined'),
 ('marbled'),('paisley'),('polka-dotted'),('smeared'),('stained'),('striped'),('swirly'),
 ('zigzagged');

INSERT INTO tactile_texture (name) VALUES
 ('braided'),('bumpy'),('crystalline'),('fibrous'),('frilly'),('gauzy'),('grooved'),
 ('knitted'),('matted'),('meshed'),('perforated'),('pleated'),('potholed'),('scaly'),
 ('spiralled'),('stratified'),('studded'),('veined'),('waffled'),('woven'),('wrinkled');
-- Migration 2: what the rooms, attributes and relations stages need (issue 6).

-- A stage that writes columns people may also set inserts its name here for the length of its
-- transaction, so that the manual-change triggers below tell its writes from a person's.
CREATE TABLE stage_writing (stage TEXT NOT NULL);

-- Every change a person makes to a settable column (by `sg3d set` or a plain SQL UPDATE) is
-- recorded in manual_change; a room's category set by hand becomes source 'manual'.
CREATE TRIGGER room_scene_category_manual AFTER UPDATE OF scene_category ON room
WHEN OLD.scene_category IS NOT NEW.scene_category AND NOT EXISTS (SELECT 1 FROM stage_writing)
BEGIN
  UPDATE room SET scene_category_source = 'manual', scene_category_confidence = NULL
   WHERE id = NEW.id;
  INSERT INTO manual_change (table_name, row_id, column, old_value, new_value)
  VALUES ('room', NEW.id, 'scene_category', OLD.scene_category, NEW.scene_category);
END;

CREATE TRIGGER room_name_manual AFTER UPDATE OF name ON room
WHEN OLD.name IS NOT NEW.name AND NOT EXISTS (SELECT 1 FROM stage_writing)
BEGIN
  INSERT INTO manual_change (table_name, row_id, column, old_value, new_value)
  VALUES ('room', NEW.id, 'name', OLD.name, NEW.name);
END;

CREATE TRIGGER object_class_manual AFTER UPDATE OF class ON object
WHEN OLD.class IS NOT NEW.class AND NOT EXISTS (SELECT 1 FROM stage_writing)
BEGIN
  INSERT INTO manual_change (table_name, row_id, column, old_value, new_value)
  VALUES ('object', NEW.id, 'class', OLD.class, NEW.class);
END;

CREATE TRIGGER object_material_manual AFTER UPDATE OF material ON object
WHEN OLD.material IS NOT NEW.material AND NOT EXISTS (SELECT 1 FROM stage_writing)
BEGIN
  INSERT INTO manual_change (table_name, row_id, column, old_value, new_value)
  VALUES ('object', NEW.id, 'material', OLD.material, NEW.material);
END;

CREATE TRIGGER object_visual_texture_manual AFTER UPDATE OF visual_texture ON object
WHEN OLD.visual_texture IS NOT NEW.visual_texture AND NOT EXISTS (SELECT 1 FROM stage_writing)
BEGIN
  INSERT INTO manual_change (table_name, row_id, column, old_value, new_value)
  VALUES ('object', NEW.id, 'visual_texture', OLD.visual_texture, NEW.visual_texture);
END;

CREATE TRIGGER object_tactile_texture_manual AFTER UPDATE OF tactile_texture ON object
WHEN OLD.tactile_texture IS NOT NEW.tactile_texture AND NOT EXISTS (SELECT 1 FROM stage_writing)
BEGIN
  INSERT INTO manual_change (table_name, row_id, column, old_value, new_value)
  VALUES ('object', NEW.id, 'tactile_texture', OLD.tactile_texture, NEW.tactile_texture);
END;

CREATE TRIGGER building_function_manual AFTER UPDATE OF function ON building
WHEN OLD.function IS NOT NEW.function AND NOT EXISTS (SELECT 1 FROM stage_writing)
BEGIN
  INSERT INTO manual_change (table_name, row_id, column, old_value, new_value)
  VALUES ('building', NEW.id, 'function', OLD.function, NEW.function);
END;

CREATE TRIGGER building_name_manual AFTER UPDATE OF name ON building
WHEN OLD.name IS NOT NEW.name AND NOT EXISTS (SELECT 1 FROM stage_writing)
BEGIN
  INSERT INTO manual_change (table_name, row_id, column, old_value, new_value)
  VALUES ('building', NEW.id, 'name', OLD.name, NEW.name);
END;

-- A person's verdict on an object (migration 7): when, and recorded like the others.
CREATE TRIGGER object_review_manual AFTER UPDATE OF review ON object
WHEN OLD.review IS NOT NEW.review AND NOT EXISTS (SELECT 1 FROM stage_writing)
BEGIN
  UPDATE object SET verified_at = CASE WHEN NEW.review IS NULL THEN NULL
                                       ELSE strftime('%Y-%m-%dT%H:%M:%SZ', 'now') END
   WHERE id = NEW.id;
  INSERT INTO manual_change (table_name, row_id, column, old_value, new_value)
  VALUES ('object', NEW.id, 'review', OLD.review, NEW.review);
END;

-- Merges people made, in force (migration 8): the kept node, the merged (deleted) node's id,
-- and a JSON snapshot of both before the merge, for undo and for carrying it over a rerun;
-- carried_edit: people's verdicts, classes, categories and names on nodes a rerun replaced,
-- waiting for the stage that makes the new ones.
CREATE TABLE object_merge (
  change_id INTEGER PRIMARY KEY REFERENCES manual_change(id),
  object_id INTEGER NOT NULL,  -- kept (gone while a rerun replaces the objects)
  merged_id INTEGER NOT NULL,                                          -- deleted
  snapshot  TEXT NOT NULL
);
CREATE INDEX object_merge_object ON object_merge(object_id);

CREATE TABLE room_merge (
  change_id INTEGER PRIMARY KEY REFERENCES manual_change(id),
  room_id   INTEGER NOT NULL,    -- kept (gone while a rerun replaces the rooms)
  merged_id INTEGER NOT NULL,                                      -- deleted
  snapshot  TEXT NOT NULL
);
CREATE INDEX room_merge_room ON room_merge(room_id);

-- A split in force: faces of object_id went to the new object new_id. snapshot: JSON object with
-- both face sets (faces: the object's before, split_faces), the object's instances and measures
-- from before, and new_id's class.
CREATE TABLE object_split (
  change_id INTEGER PRIMARY KEY REFERENCES manual_change(id),
  object_id INTEGER NOT NULL,  -- split (gone while a rerun replaces the objects)
  new_id    INTEGER NOT NULL,  -- made of the split faces
  snapshot  TEXT NOT NULL
);
CREATE INDEX object_split_object ON object_split(object_id);

-- A person's own mask for an object, or an object they added (migration 13): the faces a mask
-- drawn on a view covers. objects: every object whose faces changed (the reshaped one first);
-- snapshot: the faces' objects, those objects' instances and measures from before, the faces
-- added and removed, the class.
CREATE TABLE object_reshape (
  change_id INTEGER PRIMARY KEY REFERENCES manual_change(id),
  object_id INTEGER NOT NULL,  -- reshaped, or added
  added     INTEGER NOT NULL CHECK (added IN (0, 1)),  -- 1: the change made the object
  objects   TEXT NOT NULL,     -- JSON array of every object whose faces changed, it first
  snapshot  TEXT NOT NULL      -- the faces' objects, the objects' instances and measures from
                               -- before; the faces added and removed; the class
);
CREATE INDEX object_reshape_object ON object_reshape(object_id);

CREATE TABLE carried_edit (
  id             INTEGER PRIMARY KEY,
  node_type      TEXT NOT NULL CHECK (node_type IN ('object', 'room')),
  old_id         INTEGER NOT NULL,  -- the deleted node's id, which its manual_change rows name
  faces          TEXT NOT NULL,     -- JSON array of its face ids
  class          TEXT,              -- objects: the class, when a person set it
  review         TEXT,              -- objects: the verdict, and when it was given
  verified_at    TEXT,
  scene_category TEXT,              -- rooms: the category, when a person set it
  name           TEXT,              -- rooms: the name, when a person set it
  changed_by     TEXT               -- who made the node's latest change
);

-- Voxel occupancy: the building-wide grid's cells (i, j, k) that each object's and room's
-- surface touches; cell (i, j, k) spans [i s, (i + 1) s) × … with s = building.voxel_size.
CREATE TABLE voxel (
  node_type TEXT NOT NULL CHECK (node_type IN ('object', 'room')),
  node_id   INTEGER NOT NULL,
  i INTEGER NOT NULL, j INTEGER NOT NULL, k INTEGER NOT NULL,
  PRIMARY KEY (node_type, node_id, i, j, k)
) WITHOUT ROWID;

CREATE TABLE voxel_grid (
  building_id INTEGER PRIMARY KEY REFERENCES building(id) ON DELETE CASCADE,
  voxel_size  REAL NOT NULL CHECK (voxel_size > 0)   -- m, edge of a cell
);

-- Action affordances per class (the paper's "action affordance" attribute).
CREATE VIEW object_affordance AS
  SELECT o.id AS object_id, o.class, a.affordance
    FROM object o JOIN class_affordance a ON a.class = o.class;

-- Parent building of each room (R,B) and parent space of objects and cameras, by name.
CREATE VIEW parent_space AS
  SELECT 'object' AS node_type, id AS node_id, room_id FROM object WHERE room_id IS NOT NULL
  UNION ALL
  SELECT 'camera', id, room_id FROM camera WHERE room_id IS NOT NULL;

INSERT INTO class_affordance (class, affordance) VALUES
 ('person','talk to'),('bicycle','ride'),('bicycle','move'),('car','drive'),('car','ride'),
 ('motorcycle','ride'),('airplane','fly'),('bus','ride'),('train','ride'),('truck','drive'),
 ('boat','ride'),('traffic light','look at'),('fire hydrant','open'),('stop sign','look at'),
 ('parking meter','pay'),('bench','sit on'),('bird','feed'),('cat','pet'),('cat','feed'),
 ('dog','pet'),('dog','walk'),('horse','ride'),('sheep','pet'),('cow','pet'),
 ('elephant','look at'),('bear','look at'),('zebra','look at'),('giraffe','look at'),
 ('backpack','carry'),('backpack','open'),('backpack','put in'),('umbrella','open'),
 ('umbrella','carry'),('handbag','carry'),('handbag','open'),('handbag','put in'),
 ('tie','wear'),('suitcase','carry'),('suitcase','open'),('suitcase','put in'),
 ('frisbee','throw'),('frisbee','catch'),('skis','ski on'),('skis','carry'),
 ('snowboard','ride'),('snowboard','carry'),('sports ball','throw'),('sports ball','kick'),
 ('sports ball','catch'),('kite','fly'),('baseball bat','swing'),('baseball bat','hold'),
 ('baseball glove','wear'),('baseball glove','catch with'),('skateboard','ride'),
 ('surfboard','ride'),('surfboard','carry'),('tennis racket','swing'),('tennis racket','hold'),
 ('bottle','drink from'),('bottle','pour'),('bottle','open'),('bottle','pick up'),
 ('wine glass','drink from'),('wine glass','pick up'),('cup','drink from'),('cup','pick up'),
 ('fork','eat with'),('fork','pick up'),('knife','cut with'),('knife','pick up'),
 ('spoon','eat with'),('spoon','pick up'),('bowl','eat from'),('bowl','put in'),
 ('bowl','pick up'),('banana','eat'),('banana','peel'),('apple','eat'),('apple','cut'),
 ('sandwich','eat'),('orange','eat'),('orange','peel'),('broccoli','eat'),('broccoli','cook'),
 ('carrot','eat'),('carrot','cut'),('hot dog','eat'),('pizza','eat'),('pizza','cut'),
 ('donut','eat'),('cake','eat'),('cake','cut'),('chair','sit on'),('chair','move'),
 ('couch','sit on'),('couch','lie on'),('potted plant','water'),('potted plant','move'),
 ('bed','sleep on'),('bed','lie on'),('bed','sit on'),('dining table','eat at'),
 ('dining table','put on'),('dining table','sit at'),('toilet','use'),('toilet','flush'),
 ('toilet','sit on'),('tv','watch'),('tv','turn on'),('laptop','type on'),('laptop','open'),
 ('laptop','turn on'),('mouse','click'),('mouse','move'),('remote','press'),('remote','pick up'),
 ('keyboard','type on'),('cell phone','call'),('cell phone','pick up'),('cell phone','look at'),
 ('microwave','open'),('microwave','heat food in'),('microwave','turn on'),('oven','open'),
 ('oven','cook in'),('oven','turn on'),('toaster','toast in'),('toaster','turn on'),
 ('sink','wash in'),('sink','turn on'),('refrigerator','open'),('refrigerator','put in'),
 ('refrigerator','take out of'),('book','read'),('book','open'),('book','pick up'),
 ('clock','look at'),('vase','put in'),('vase','move'),('scissors','cut with'),
 ('scissors','pick up'),('teddy bear','hug'),('teddy bear','pick up'),('hair drier','dry with'),
 ('hair drier','turn on'),('toothbrush','brush with'),('toothbrush','pick up');
