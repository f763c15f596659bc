-- Statements of sg3d eval.

-- name: eval_building
SELECT scan_checksum, name FROM building ORDER BY id LIMIT 1;

-- name: eval_mesh_checksum
SELECT checksum FROM mesh ORDER BY id LIMIT 1;

-- name: eval_cameras
SELECT id, name, width, height FROM camera WHERE projection = 'equirectangular' ORDER BY id;

-- name: eval_camera_by_name
SELECT id, width, height FROM camera WHERE name = ?1;

-- name: eval_instances
SELECT class, coalesce(score, 1.0), mask_rle FROM pano_instance WHERE camera_id = ?1 AND stage = ?2
ORDER BY id;

-- name: eval_stage_present
SELECT count(*) FROM pano_instance WHERE stage = ?1;

-- name: eval_objects
SELECT id, class, coalesce(score, 1.0) FROM object WHERE source IN (?1, ?2) ORDER BY id;

-- name: eval_object_faces
SELECT object_id, face_id FROM face_segment WHERE object_id IS NOT NULL ORDER BY object_id, face_id;

-- name: eval_camera_poses
SELECT width, height, px, py, pz, qw, qx, qy, qz FROM camera WHERE projection = 'equirectangular'
ORDER BY id;

-- name: eval_rooms
SELECT id, coalesce(scene_category, '') FROM room ORDER BY id;

-- name: eval_room_faces
SELECT face_id, room_id FROM face_segment WHERE room_id IS NOT NULL;
