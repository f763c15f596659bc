-- Statements of sg3d plot.

-- name: plot_floor
SELECT f.id, f.z_floor, f.z_ceiling, b.name FROM floor f JOIN building b ON b.id = f.building_id
WHERE f.number = ?1;

-- name: plot_floor_numbers
SELECT group_concat(number, ', ') FROM (SELECT number FROM floor ORDER BY number);

-- name: plot_rooms
SELECT id, coalesce(name, 'room ' || id), scene_category, scene_category_confidence
FROM room WHERE floor_id = ?1 ORDER BY id;

-- name: plot_room_faces
SELECT f.face_id, f.room_id FROM face_segment f JOIN room r ON r.id = f.room_id
WHERE r.floor_id = ?1;

-- name: plot_objects
SELECT o.id, o.class, coalesce(o.obb_center_x, o.location_x), coalesce(o.obb_center_y, o.location_y),
       coalesce(o.obb_size_x, o.size_x), coalesce(o.obb_size_y, o.size_y),
       coalesce(o.obb_qw, 1), coalesce(o.obb_qz, 0)
FROM object o JOIN room r ON r.id = o.room_id
WHERE r.floor_id = ?1 AND o.location_x IS NOT NULL ORDER BY o.id;

-- name: plot_cameras
SELECT c.id, c.name, c.px, c.py, c.pz, c.qw, c.qx, c.qy, c.qz, c.projection = 'pinhole', c.fov_h
FROM camera c JOIN room r ON r.id = c.room_id WHERE r.floor_id = ?1 ORDER BY c.id;

-- name: plot_camera
SELECT name, width, height, image_path, projection, coalesce(image_checksum, '') FROM camera
WHERE id = ?1;

-- name: plot_stage_present
SELECT count(*) FROM pano_instance WHERE camera_id = ?1 AND stage = ?2;
