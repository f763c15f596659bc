-- Statements of sg3d catalog (docs/CATALOG.md).

-- name: catalog_create
-- What makes an sg3d database a catalogue: where each building came from, with the offsets its
-- ids were moved by (catalogue id = the id in the building's own database + offset), a building
-- column on the tables that have none, and the indexes that make replacing one building's rows
-- and grouping by building cheap.
CREATE TABLE catalog_source (
  building_id     INTEGER PRIMARY KEY REFERENCES building(id) ON DELETE CASCADE,
  database_path   TEXT NOT NULL UNIQUE,  -- canonical absolute path of the building's database
  schema_version  INTEGER NOT NULL,
  database_bytes  INTEGER,
  added_at        TEXT NOT NULL DEFAULT (strftime('%Y-%m-%dT%H:%M:%SZ', 'now')),
  building_offset INTEGER NOT NULL, floor_offset INTEGER NOT NULL, room_offset INTEGER NOT NULL,
  object_offset   INTEGER NOT NULL, camera_offset INTEGER NOT NULL
);
ALTER TABLE object_pair ADD COLUMN building_id INTEGER;
ALTER TABLE room_pair ADD COLUMN building_id INTEGER;
ALTER TABLE attribute ADD COLUMN building_id INTEGER;
ALTER TABLE stage_run ADD COLUMN building_id INTEGER;
ALTER TABLE manual_change ADD COLUMN building_id INTEGER;
CREATE INDEX catalog_object_building ON object(building_id);
CREATE INDEX catalog_camera_room ON camera(room_id);
CREATE INDEX catalog_room_floor ON room(floor_id);
CREATE INDEX catalog_object_pair_b ON object_pair(object_b);
CREATE INDEX catalog_object_pair_building ON object_pair(building_id);
CREATE INDEX catalog_room_pair_b ON room_pair(room_b);
CREATE INDEX catalog_room_pair_building ON room_pair(building_id);
CREATE INDEX catalog_attribute_building ON attribute(building_id);
CREATE INDEX catalog_stage_run_building ON stage_run(building_id);
CREATE INDEX catalog_manual_change_building ON manual_change(building_id);

-- name: catalog_is
SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = 'catalog_source';

-- name: catalog_offsets_table
CREATE TEMP TABLE IF NOT EXISTS catalog_offset (
  building INTEGER, floor INTEGER, room INTEGER, object INTEGER, camera INTEGER,
  attribute INTEGER, stage_run INTEGER, manual_change INTEGER, new_building INTEGER);

-- name: catalog_set_offsets
-- The attached building (schema src) goes after every row already in the catalogue.
DELETE FROM temp.catalog_offset;
INSERT INTO temp.catalog_offset
SELECT b, (SELECT coalesce(max(id), 0) FROM main.floor),
       (SELECT coalesce(max(id), 0) FROM main.room),
       (SELECT coalesce(max(id), 0) FROM main.object),
       (SELECT coalesce(max(id), 0) FROM main.camera),
       (SELECT coalesce(max(id), 0) FROM main.attribute),
       (SELECT coalesce(max(id), 0) FROM main.stage_run),
       (SELECT coalesce(max(id), 0) FROM main.manual_change),
       (SELECT id FROM src.building) + b
FROM (SELECT coalesce(max(id), 0) AS b FROM main.building);

-- name: catalog_columns
-- A table's columns in the catalogue (?1 the table, ?2 the schema: main or src).
SELECT name FROM pragma_table_info(?1, ?2) ORDER BY cid;

-- name: catalog_find_source
SELECT building_id FROM catalog_source WHERE database_path = ?1;

-- name: catalog_delete_pairs
DELETE FROM object_pair WHERE building_id = ?1;

-- name: catalog_delete_room_pairs
DELETE FROM room_pair WHERE building_id = ?1;

-- name: catalog_delete_attributes
DELETE FROM attribute WHERE building_id = ?1;

-- name: catalog_delete_stage_runs
DELETE FROM stage_run WHERE building_id = ?1;

-- name: catalog_delete_manual_changes
DELETE FROM manual_change WHERE building_id = ?1;

-- name: catalog_delete_building
-- Floors, rooms, objects, cameras and the catalog_source row go with it (ON DELETE CASCADE).
DELETE FROM building WHERE id = ?1;

-- name: catalog_delete_boxes
-- After the building's nodes went: the boxes of nodes no longer there.
DELETE FROM object_box WHERE id NOT IN (SELECT id FROM object);
DELETE FROM room_box WHERE id NOT IN (SELECT id FROM room);

-- name: catalog_record_source
INSERT INTO catalog_source (building_id, database_path, schema_version, database_bytes,
                            building_offset, floor_offset, room_offset, object_offset,
                            camera_offset)
SELECT new_building, ?1, ?2, ?3, building, floor, room, object, camera FROM temp.catalog_offset;

-- name: catalog_building_of_source
-- A database given to the catalogue: its buildings and their name.
SELECT count(*), coalesce(min(name), '') FROM building;

-- name: catalog_counts
SELECT (SELECT count(*) FROM building), (SELECT count(*) FROM room),
       (SELECT count(*) FROM object), (SELECT count(*) FROM camera);
