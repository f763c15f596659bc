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
