-- Statements of the query layer (query/).

-- name: query_camera
SELECT projection, width, height, fx, fy, cx, cy, px, py, pz, qw, qx, qy, qz
FROM camera WHERE id = ?1;

-- name: query_camera_named
SELECT id FROM camera WHERE name = ?1 ORDER BY id LIMIT 1;

-- name: query_camera_refined
-- The pose the project stage refined against the mesh (schema 5 on), which its back-projected
-- instances were cast from.
SELECT px, py, pz, qw, qx, qy, qz FROM camera_pose_refined WHERE camera_id = ?1;

-- name: query_objects
SELECT id, class, location_x, location_y, location_z FROM object ORDER BY id;

-- name: query_rooms
SELECT id, coalesce(name, ''), location_x, location_y, location_z FROM room ORDER BY id;
