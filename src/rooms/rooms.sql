-- Statements of the rooms stage.

-- name: rooms_given
-- Rooms that came with the scan (ingest), which the stage keeps instead of segmenting.
SELECT id, scene_category_source FROM room WHERE source = 'scan' ORDER BY id;

-- name: rooms_given_faces
SELECT f.face_id, f.room_id FROM face_segment f JOIN room r ON r.id = f.room_id
WHERE r.source = 'scan';

-- name: rooms_objects
SELECT id, class, score FROM object WHERE source != 'ground_truth' ORDER BY id;

-- name: rooms_object_faces
SELECT f.face_id, f.object_id FROM face_segment f JOIN object o ON o.id = f.object_id
WHERE o.source != 'ground_truth';

-- name: rooms_cameras
SELECT id, px, py, pz FROM camera ORDER BY id;

-- name: rooms_insert_floor
INSERT INTO floor (building_id, number, z_floor, z_ceiling) VALUES (?1, ?2, ?3, ?4);

-- name: update_num_floors
UPDATE building SET num_floors = ?2 WHERE id = ?1;

-- name: rooms_insert_room
INSERT INTO room (building_id, floor_id, name, scene_category, scene_category_confidence,
                  scene_category_source, source, id)
VALUES (?1, ?2, ?3, ?4, ?5, ?6, 'automatic', ?7);

-- name: update_given_room
-- A scan's room keeps a category set by hand or by the scan; otherwise it is inferred.
UPDATE room SET floor_id = ?2,
  scene_category = CASE WHEN scene_category_source IN ('manual', 'scan', 'ground_truth')
                        THEN scene_category ELSE ?3 END,
  scene_category_confidence = CASE WHEN scene_category_source IN ('manual', 'scan', 'ground_truth')
                        THEN scene_category_confidence ELSE ?4 END,
  scene_category_source = CASE WHEN scene_category_source IN ('manual', 'scan', 'ground_truth')
                        THEN scene_category_source ELSE 'inferred' END
WHERE id = ?1;

-- name: upsert_face_rooms
-- Multi-row (db/bulk_insert.h): the value groups go between this and upsert_face_rooms_tail.
INSERT INTO face_segment (face_id, room_id) VALUES

-- name: upsert_face_rooms_tail
ON CONFLICT (face_id) DO UPDATE SET room_id = excluded.room_id

-- name: update_object_room
UPDATE object SET room_id = ?2 WHERE id = ?1;

-- name: rooms_update_camera_room
UPDATE camera SET room_id = ?2 WHERE id = ?1;

-- name: clear_rooms_outputs
-- What this stage wrote, deleted when it or an earlier stage reruns (the pipeline's
-- stage registry hands it to db::StageScope, which marks the stage as writing: the
-- manual-change triggers ignore these updates).
-- People's categories and names on automatic rooms wait in carried_edit for the new rooms.
INSERT INTO carried_edit (node_type, old_id, faces, scene_category, name, changed_by)
SELECT 'room', r.id,
       (SELECT json_group_array(f.face_id) FROM face_segment f WHERE f.room_id = r.id),
       CASE WHEN r.scene_category_source = 'manual' THEN r.scene_category END,
       CASE WHEN EXISTS (SELECT 1 FROM manual_change m WHERE m.table_name = 'room'
                         AND m.row_id = r.id AND m.column = 'name') THEN r.name END,
       (SELECT m.changed_by FROM manual_change m WHERE m.table_name = 'room'
         AND m.row_id = r.id ORDER BY m.id DESC LIMIT 1)
FROM room r
WHERE r.source = 'automatic' AND (r.scene_category_source = 'manual' OR EXISTS
  (SELECT 1 FROM manual_change m WHERE m.table_name = 'room' AND m.row_id = r.id
   AND m.column = 'name'));
UPDATE object SET room_id = NULL WHERE source != 'ground_truth';
UPDATE camera SET room_id = NULL;
DELETE FROM face_segment
  WHERE object_id IS NULL AND room_id IN (SELECT id FROM room WHERE source = 'automatic');
UPDATE face_segment SET room_id = NULL
  WHERE room_id IN (SELECT id FROM room WHERE source = 'automatic');
DELETE FROM room WHERE source = 'automatic';
UPDATE room SET scene_category = NULL, scene_category_confidence = NULL,
                scene_category_source = NULL
  WHERE scene_category_source = 'inferred';
UPDATE room SET floor_id = NULL;
DELETE FROM floor;
UPDATE building SET num_floors = NULL;

-- name: rooms_panorama_classes
-- What each panorama's aggregated instances show, for the fixtures of the room it stands in:
-- the camera's position, a class and how many instances of it (score at least 0.5).
SELECT c.px, c.py, c.pz, i.class, count(*)
FROM pano_instance i JOIN camera c ON c.id = i.camera_id
WHERE i.stage = 'aggregate' AND coalesce(i.score, 1.0) >= 0.5
GROUP BY c.id, i.class;
