-- Statements of the query layer (query/).

-- name: query_camera
SELECT projection, width, height, fx, fy, cx, cy, px, py, pz, qw, qx, qy, qz
FROM camera WHERE id = ?1;

-- name: query_camera_lens
-- A pinhole camera's lens distortion (schema 11 on); NULL: none.
SELECT k1, k2, p1, p2, k3 FROM camera WHERE id = ?1;

-- name: query_camera_refined
-- The pose the project stage refined against the mesh (schema 5 on), which its back-projected
-- instances were cast from.
SELECT px, py, pz, qw, qx, qy, qz FROM camera_pose_refined WHERE camera_id = ?1;

-- name: query_objects
SELECT id, class, location_x, location_y, location_z FROM object ORDER BY id;

-- name: query_rooms
SELECT id, coalesce(name, ''), location_x, location_y, location_z FROM room ORDER BY id;

-- name: query_catalog_path
-- On a catalogue (sg3d catalog), the own database of the building named ?1 ('' for any).
-- No row: the database is no catalogue (or names no such building).
SELECT s.database_path FROM catalog_source s JOIN building b ON b.id = s.building_id
WHERE ?1 = '' OR b.name = ?1 ORDER BY s.building_id LIMIT 1;

-- name: query_is_catalog
SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name = 'catalog_source';

-- name: query_object_pairs
-- The stored relations of the pairs (?1, b), b > ?1 (the pair table's key).
SELECT object_b, same_room_id, volume_ratio, support, support_gap, containment
FROM object_pair WHERE object_a = ?1 ORDER BY object_b;
