-- Statements of the frame stage.


-- name: frame_panoramas
SELECT id, name FROM camera WHERE projection = 'equirectangular' ORDER BY id;

-- name: insert_frame
INSERT INTO frame (camera_id, frame_set, name, yaw, pitch, fov, size)
VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7);

-- name: frames_of_camera
SELECT id, name, yaw, pitch, fov, size FROM frame WHERE camera_id = ?1 ORDER BY id;
