-- Statements of the frame stage.


-- name: insert_frame
INSERT INTO frame (camera_id, frame_set, name, yaw, pitch, fov, size, tile_x, tile_y,
                   tile_width, tile_height)
VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11);

-- name: frames_of_camera
SELECT id, name, yaw, pitch, fov, size, tile_x, tile_y, tile_width, tile_height FROM frame
WHERE camera_id = ?1 ORDER BY id;

-- name: clear_frame_outputs
-- What this stage wrote, deleted when it or an earlier stage reruns (the pipeline's
-- stage registry hands it to db::StageScope, which marks the stage as writing: the
-- manual-change triggers ignore these updates).
DELETE FROM frame;

-- name: depth_image_paths
-- The depth images readers found (schema 14 on; framing/depth_image.h).
SELECT id, depth_path FROM camera WHERE depth_path IS NOT NULL;
