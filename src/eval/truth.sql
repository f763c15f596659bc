-- Statements of sg3d truth (eval/truth.h).

-- name: truth_class_known
SELECT 1 FROM class WHERE name = ?1;

-- name: truth_insert_object
INSERT INTO object (building_id, class, score, source, location_x, location_y, location_z,
                    size_x, size_y, size_z, surface_area)
VALUES (?1, ?2, 1.0, 'ground_truth', ?3, ?4, ?5, ?6, ?7, ?8, ?9);

-- name: truth_object_name
-- The object's name in the label file (e.g. chair_3), as a node attribute (docs/EVALUATION.md).
INSERT INTO attribute (node_type, node_id, key, value, source)
VALUES ('object', ?1, 'name', ?2, 'ground_truth');

-- name: truth_object_faces
-- Multi-row (db/bulk_insert.h): the value groups go between this and truth_object_faces_tail.
INSERT INTO face_segment (face_id, object_id) VALUES

-- name: truth_object_faces_tail
ON CONFLICT (face_id) DO UPDATE SET object_id = excluded.object_id

-- name: truth_insert_instance
INSERT INTO pano_instance (camera_id, stage, class, score, area, bbox_x, bbox_y, bbox_w, bbox_h,
                           mask_rle, object_id)
VALUES (?1, 'ground_truth', ?2, NULL, ?3, ?4, ?5, ?6, ?7, ?8, ?9);

-- name: truth_rooms
-- The scan's rooms and their given categories are the truth's.
UPDATE room SET source = 'ground_truth',
  scene_category_source = CASE WHEN scene_category IS NULL THEN NULL ELSE 'ground_truth' END
WHERE source = 'scan';

-- name: truth_camera_room
UPDATE camera SET room_id = ?2 WHERE id = ?1;

-- name: truth_room_count
SELECT count(*) FROM room;

-- name: clear_truth_outputs
DELETE FROM pano_instance WHERE stage = 'ground_truth';
UPDATE camera SET room_id = NULL;
UPDATE face_segment SET object_id = NULL
  WHERE object_id IN (SELECT id FROM object WHERE source = 'ground_truth');
DELETE FROM attribute WHERE node_type = 'object' AND key = 'name' AND source = 'ground_truth';
DELETE FROM object WHERE source = 'ground_truth';
DELETE FROM face_structure WHERE source = 'ground_truth';
