-- Statements of the typed readers (db/readers.h); each one's columns are read in readers.cc.

-- name: read_building
SELECT id, name, source_path, source_format FROM building ORDER BY id LIMIT 1;

-- name: find_camera
-- By name first: a camera may be named with digits only.
SELECT id FROM camera WHERE name = ?1
UNION ALL SELECT id FROM camera WHERE CAST(id AS TEXT) = ?1
LIMIT 1;

-- name: read_panoramas
SELECT id, name, width, height, image_path, px, py, pz, qw, qx, qy, qz,
       coalesce(image_checksum, '') FROM camera
WHERE projection = 'equirectangular' ORDER BY id;

-- name: read_cameras
-- Every camera the pipeline frames: panoramas and posed pinhole images (schema 11 on).
SELECT id, name, width, height, image_path, px, py, pz, qw, qx, qy, qz,
       coalesce(image_checksum, ''), projection, fx, fy, cx, cy, k1, k2, p1, p2, k3 FROM camera
ORDER BY id;

-- name: read_cameras_before_lenses
-- The same before schema 11, which added the lens distortion.
SELECT id, name, width, height, image_path, px, py, pz, qw, qx, qy, qz,
       coalesce(image_checksum, ''), projection, fx, fy, cx, cy, NULL, NULL, NULL, NULL, NULL
FROM camera ORDER BY id;

-- name: read_refined_poses
-- Schema 5 on (readers.cc checks the version first).
SELECT camera_id, px, py, pz, qw, qx, qy, qz FROM camera_pose_refined;

-- name: read_instances
SELECT id, class, score, mask_rle, object_id FROM pano_instance
WHERE camera_id = ?1 AND stage = ?2 ORDER BY id;

-- name: read_object_faces
SELECT face_id, object_id FROM face_segment WHERE object_id IS NOT NULL ORDER BY face_id;

-- name: read_room_faces
SELECT face_id, room_id FROM face_segment WHERE room_id IS NOT NULL ORDER BY face_id;

-- name: read_face_structure
SELECT face_id, class FROM face_structure;

-- name: clear_face_structure
DELETE FROM face_structure WHERE source = ?1;

-- name: insert_face_structure
-- Multi-row (db/bulk_insert.h): the value groups go between this and insert_face_structure_tail.
INSERT INTO face_structure (face_id, class, source) VALUES

-- name: insert_face_structure_tail
ON CONFLICT (face_id) DO NOTHING
