-- Statements of the synth stage (ground-truth database).

-- name: insert_floor
INSERT INTO floor (building_id, number, z_floor, z_ceiling) VALUES (?1, ?2, ?3, ?4);

-- name: update_building_gt
UPDATE building SET function = 'residential', num_floors = ?2, floor_area = ?3 WHERE id = ?1;

-- name: insert_room
INSERT INTO room (building_id, floor_id, name, scene_category, scene_category_confidence,
                  scene_category_source, source, floor_area, location_x, location_y, location_z,
                  size_x, size_y, size_z, volume)
VALUES (?1, ?2, ?3, ?4, 1.0, 'ground_truth', 'ground_truth', ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12);

-- name: insert_object
INSERT INTO object (building_id, room_id, class, score, source, location_x, location_y,
                    location_z, size_x, size_y, size_z, surface_area)
VALUES (?1, ?2, ?3, 1.0, 'ground_truth', ?4, ?5, ?6, ?7, ?8, ?9, ?10);

-- name: insert_face_segment
INSERT INTO face_segment (face_id, object_id, room_id) VALUES (?1, ?2, ?3);

-- name: update_camera_room
UPDATE camera SET room_id = ?2 WHERE building_id = ?1 AND name = ?3;

-- name: insert_pano_instance
INSERT INTO pano_instance (camera_id, stage, class, score, area, bbox_x, bbox_y, bbox_w, bbox_h,
                           mask_rle, object_id)
SELECT id, 'ground_truth', ?3, 1.0, ?4, ?5, ?6, ?7, ?8, ?9, ?10 FROM camera
WHERE building_id = ?1 AND name = ?2;
