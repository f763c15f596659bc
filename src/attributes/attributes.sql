-- Statements of the attributes stage.

-- name: attr_objects
SELECT id FROM object ORDER BY id;

-- name: attr_rooms
SELECT r.id, f.z_floor, f.z_ceiling FROM room r LEFT JOIN floor f ON f.id = r.floor_id
ORDER BY r.id;

-- name: update_object_attributes
UPDATE object SET location_x = ?2, location_y = ?3, location_z = ?4,
                  size_x = ?5, size_y = ?6, size_z = ?7,
                  obb_center_x = ?8, obb_center_y = ?9, obb_center_z = ?10,
                  obb_size_x = ?11, obb_size_y = ?12, obb_size_z = ?13,
                  obb_qw = ?14, obb_qx = ?15, obb_qy = ?16, obb_qz = ?17,
                  volume = ?18, floor_area = ?19, surface_area = ?20, voxel_count = ?21
WHERE id = ?1;

-- name: update_room_attributes
UPDATE room SET location_x = ?2, location_y = ?3, location_z = ?4,
                size_x = ?5, size_y = ?6, size_z = ?7,
                floor_area = ?8, volume = ?9, voxel_count = ?10
WHERE id = ?1;

-- name: update_building_attributes
UPDATE building SET center_x = ?2, center_y = ?3, center_z = ?4, size_x = ?5, size_y = ?6,
                    size_z = ?7, floor_area = ?8, volume = ?9
WHERE id = ?1;

-- name: infer_building_function
-- A building with a bedroom is residential; other functions are set by hand (`sg3d set`).
-- A function set by hand is never overwritten.
UPDATE building SET function = 'residential'
WHERE id = ?1 AND function IS NULL
  AND EXISTS (SELECT 1 FROM room WHERE building_id = ?1
              AND scene_category IN ('bedroom', 'childs_room'))
  AND NOT EXISTS (SELECT 1 FROM manual_change m WHERE m.table_name = 'building'
                  AND m.row_id = ?1 AND m.column = 'function');

-- name: insert_voxel_grid
INSERT INTO voxel_grid (building_id, voxel_size) VALUES (?1, ?2);

-- name: insert_voxels
-- Multi-row (db/bulk_insert.h): hundreds of thousands of voxels per building.
INSERT INTO voxel (node_type, node_id, i, j, k) VALUES

-- name: clear_attributes_outputs
-- What this stage wrote, deleted when it or an earlier stage reruns (the pipeline's
-- stage registry hands it to db::StageScope, which marks the stage as writing: the
-- manual-change triggers ignore these updates).
UPDATE object SET obb_center_x = NULL, obb_center_y = NULL, obb_center_z = NULL,
                  obb_size_x = NULL, obb_size_y = NULL, obb_size_z = NULL, obb_qw = NULL,
                  obb_qx = NULL, obb_qy = NULL, obb_qz = NULL, volume = NULL, floor_area = NULL,
                  voxel_count = NULL
  WHERE source != 'ground_truth';
UPDATE room SET floor_area = NULL, location_x = NULL, location_y = NULL, location_z = NULL,
                size_x = NULL, size_y = NULL, size_z = NULL, volume = NULL, voxel_count = NULL
  WHERE source != 'ground_truth';
UPDATE building SET floor_area = NULL, volume = NULL;
UPDATE building SET function = NULL
  WHERE NOT EXISTS (SELECT 1 FROM manual_change m WHERE m.table_name = 'building'
                    AND m.row_id = building.id AND m.column = 'function');
DELETE FROM voxel;
DELETE FROM voxel_grid;
