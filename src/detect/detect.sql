-- Statements of the detect stage and its detectors.

-- name: oracle_camera
SELECT id, width, height, px, py, pz, qw, qx, qy, qz FROM camera WHERE name = ?1;

-- name: oracle_instances
SELECT p.object_id, p.mask_rle, o.class FROM pano_instance p JOIN object o ON o.id = p.object_id
WHERE p.camera_id = ?1 AND p.stage = 'ground_truth' ORDER BY p.object_id;

-- name: oracle_room_classes
SELECT o.class FROM object o JOIN room r ON r.id = o.room_id WHERE r.name = ?1 ORDER BY o.id;

-- name: insert_detection
INSERT INTO detection (frame_id, detector, class, score, bbox_x, bbox_y, bbox_w, bbox_h, mask_rle)
VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9);

-- name: detect_frame_count
SELECT count(*) FROM frame;

-- name: all_frames
SELECT id, name, coalesce(tile_width, size), coalesce(tile_height, size) FROM frame ORDER BY id;

-- name: all_classes
SELECT id, name FROM class ORDER BY id;

-- name: all_classes_full
SELECT id, name, supercategory FROM class ORDER BY id;

-- name: clear_detect_outputs
-- What this stage wrote, deleted when it or an earlier stage reruns (the pipeline's
-- stage registry hands it to db::StageScope, which marks the stage as writing: the
-- manual-change triggers ignore these updates).
DELETE FROM detection;
