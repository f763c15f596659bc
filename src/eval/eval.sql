-- Statements of sg3d eval.

-- name: eval_stage_present
SELECT count(*) FROM pano_instance WHERE stage = ?1;

-- name: eval_objects
SELECT id, class, coalesce(score, 1.0) FROM object WHERE source IN (?1, ?2) ORDER BY id;

-- name: eval_accepted_objects
-- Schema 7 on (eval.cc checks the version first).
SELECT id FROM object WHERE review = 'accepted' ORDER BY id;

-- name: eval_rooms
SELECT id, coalesce(scene_category, ''), coalesce(name, 'room ' || id) FROM room ORDER BY id;

-- name: eval_truth_parameters
-- The parameters of the latest `sg3d truth` run: its annotated classes, if a dataset gave them.
SELECT parameters FROM stage_run WHERE stage = 'truth' ORDER BY id DESC LIMIT 1;

-- name: eval_camera_rooms
SELECT name, room_id FROM camera WHERE room_id IS NOT NULL ORDER BY id;

-- name: eval_framed_cameras
-- The cameras a build framed: those it looked at (the others, left out by --image-stride,
-- are not scored).
SELECT DISTINCT c.name FROM frame f JOIN camera c ON c.id = f.camera_id;
