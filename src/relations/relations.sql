-- Statements of the relations stage.

-- name: rel_objects
SELECT id, room_id, volume, size_x, size_y, size_z, floor_area FROM object ORDER BY id;

-- name: rel_rooms
SELECT id, volume, size_x, size_y, size_z, floor_area FROM room ORDER BY id;

-- name: insert_object_pair
INSERT INTO object_pair (object_a, object_b, same_room_id, volume_ratio, size_x_ratio,
                         size_y_ratio, size_z_ratio, floor_area_ratio, surface_distance,
                         support, support_gap, containment)
VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12);

-- name: insert_object_box
INSERT INTO object_box (id, min_x, max_x, min_y, max_y, min_z, max_z)
VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7);

-- name: insert_room_box
INSERT INTO room_box (id, min_x, max_x, min_y, max_y, min_z, max_z)
VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7);

-- name: insert_room_pair
INSERT INTO room_pair (room_a, room_b, volume_ratio, size_x_ratio, size_y_ratio, size_z_ratio,
                       floor_area_ratio)
VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7);

-- name: clear_relations_outputs
-- What this stage wrote, deleted when it or an earlier stage reruns (the pipeline's
-- stage registry hands it to db::StageScope, which marks the stage as writing: the
-- manual-change triggers ignore these updates).
DELETE FROM object_pair;
DELETE FROM room_pair;
DELETE FROM object_box;
DELETE FROM room_box;
