-- Statements of sg3d serve (docs/SERVE.md). Rows read by column name go out as JSON objects.

-- name: serve_building
SELECT * FROM building ORDER BY id LIMIT 1;

-- name: serve_floors
SELECT f.id, f.number, f.z_floor, f.z_ceiling,
       (SELECT count(*) FROM room r WHERE r.floor_id = f.id) AS rooms
FROM floor f ORDER BY f.number;

-- name: serve_rooms_by_category
SELECT coalesce(scene_category, '(none)') AS category, count(*) AS rooms FROM room
GROUP BY 1 ORDER BY 2 DESC, 1;

-- name: serve_objects_by_class
SELECT class, count(*) AS objects, count(CASE WHEN review = 'accepted' THEN 1 END) AS accepted,
       count(CASE WHEN review = 'rejected' THEN 1 END) AS rejected
FROM object GROUP BY 1 ORDER BY 2 DESC, 1;

-- name: serve_stages
SELECT id, stage, started_at, finished_at, rows_written, message, cleared_by FROM stage_run
ORDER BY id;

-- name: serve_progress
-- Verified / total per layer: objects with a verdict; rooms whose category a person set.
SELECT (SELECT count(*) FROM object) AS objects,
       (SELECT count(*) FROM object WHERE review IS NOT NULL) AS objects_reviewed,
       (SELECT count(*) FROM object WHERE review = 'accepted') AS objects_accepted,
       (SELECT count(*) FROM object WHERE review = 'rejected') AS objects_rejected,
       (SELECT count(*) FROM room) AS rooms,
       (SELECT count(*) FROM room WHERE scene_category_source = 'manual') AS rooms_set,
       (SELECT count(*) FROM camera) AS cameras;

-- name: serve_objects
SELECT o.id, o.class, o.score, o.source, o.room_id, r.name AS room, r.scene_category, o.views,
       o.review, o.verified_at
FROM object o LEFT JOIN room r ON r.id = o.room_id ORDER BY o.id;

-- name: serve_object
SELECT * FROM object WHERE id = ?1;

-- name: serve_object_relations
-- Every stored relationship of the object: its pairs, both ways, with the other's class.
SELECT p.other_id AS other, o.class, p.room_id AS same_room,
       m.relation AS magnitude, m.volume_ratio,
       (SELECT surface_distance FROM object_pair q
         WHERE q.object_a = min(p.object_id, p.other_id)
           AND q.object_b = max(p.object_id, p.other_id)) AS surface_distance
FROM (SELECT object_a AS object_id, object_b AS other_id, same_room_id AS room_id
        FROM object_pair WHERE object_a = ?1
      UNION ALL
      SELECT object_b, object_a, same_room_id FROM object_pair WHERE object_b = ?1) p
JOIN object o ON o.id = p.other_id
LEFT JOIN relative_magnitude m ON m.object_id = p.object_id AND m.other_id = p.other_id
ORDER BY surface_distance, p.other_id;

-- name: serve_affordances
SELECT affordance FROM object_affordance WHERE object_id = ?1 ORDER BY 1;

-- name: serve_node_attributes
SELECT key, value, source, created_at FROM attribute WHERE node_type = ?1 AND node_id = ?2
ORDER BY key;

-- name: serve_node_changes
SELECT id, column, old_value, new_value, changed_by, changed_at FROM manual_change
WHERE table_name = ?1 AND row_id = ?2 ORDER BY id DESC;

-- name: serve_object_cameras
-- The cameras whose final instances show the object (project stage; ground_truth in a gt.db),
-- panoramas first, largest first: the first is where its verification view is made, the
-- panorama export.sql's export_crops takes; a building of posed images alone shows the image
-- with the largest.
SELECT p.camera_id AS camera, c.name, p.area FROM pano_instance p JOIN camera c ON c.id = p.camera_id
WHERE p.object_id = ?1 AND p.stage IN ('project', 'ground_truth')
ORDER BY c.projection = 'pinhole', p.area DESC, p.camera_id;

-- name: serve_object_box
SELECT min_x, min_y, min_z, max_x, max_y, max_z FROM object_box WHERE id = ?1;

-- name: serve_rooms
SELECT r.id, r.name, r.scene_category, r.scene_category_confidence, r.scene_category_source,
       r.floor_area, f.number AS floor,
       (SELECT count(*) FROM object o WHERE o.room_id = r.id) AS objects
FROM room r LEFT JOIN floor f ON f.id = r.floor_id ORDER BY r.id;

-- name: serve_room
SELECT * FROM room WHERE id = ?1;

-- name: serve_room_objects
SELECT id, class, score, review FROM object WHERE room_id = ?1 ORDER BY class, id;

-- name: serve_room_cameras
SELECT id, name FROM camera WHERE room_id = ?1 ORDER BY id;

-- name: serve_room_pairs
SELECT p.other_id AS other, r.name, r.scene_category, p.relation, p.volume_ratio
FROM room_relative_magnitude p JOIN room r ON r.id = p.other_id WHERE p.room_id = ?1
ORDER BY p.other_id;

-- name: serve_cameras
SELECT c.id, c.name, c.projection, c.width, c.height, c.room_id, r.name AS room
FROM camera c LEFT JOIN room r ON r.id = c.room_id ORDER BY c.id;

-- name: serve_camera
SELECT id, name, projection, width, height, fx, fy, cx, cy, fov_h, fov_v, px, py, pz,
       qw, qx, qy, qz, room_id, image_checksum FROM camera WHERE id = ?1;

-- name: serve_camera_image
SELECT image_path, projection, coalesce(image_checksum, '') AS image_checksum FROM camera
WHERE id = ?1;

-- name: serve_camera_stages
SELECT stage, count(*) AS instances FROM pano_instance WHERE camera_id = ?1 GROUP BY 1
ORDER BY 1;

-- name: serve_camera_instances
SELECT p.id, p.object_id, p.class, p.score, p.area, p.mask_rle, c.width, c.height
FROM pano_instance p JOIN camera c ON c.id = p.camera_id
WHERE p.camera_id = ?1 AND p.stage = ?2 ORDER BY p.area DESC;

-- name: serve_changes
SELECT id, table_name, row_id, column, old_value, new_value, changed_by, changed_at
FROM manual_change ORDER BY id DESC LIMIT ?1;

-- name: serve_objects_nearby
-- What a person may merge object ?1 with: the other objects by the distance of their centres
-- (m), nearest first.
SELECT o.id, o.class, o.score, o.room_id,
       round(sqrt((o.location_x - t.location_x) * (o.location_x - t.location_x) +
                  (o.location_y - t.location_y) * (o.location_y - t.location_y) +
                  (o.location_z - t.location_z) * (o.location_z - t.location_z)), 2) AS distance
FROM object o, object t WHERE t.id = ?1 AND o.id != ?1 AND o.building_id = t.building_id
ORDER BY distance IS NULL, distance, o.id LIMIT 12;

-- name: serve_rooms_nearby
-- What a person may merge room ?1 with: the other rooms of its floor, nearest first.
SELECT r.id, r.name, r.scene_category,
       round(sqrt((r.location_x - t.location_x) * (r.location_x - t.location_x) +
                  (r.location_y - t.location_y) * (r.location_y - t.location_y)), 2) AS distance
FROM room r, room t WHERE t.id = ?1 AND r.id != ?1 AND r.building_id = t.building_id
  AND r.floor_id IS t.floor_id
ORDER BY distance IS NULL, distance, r.id LIMIT 20;

-- name: serve_vocabulary_scene_categories
SELECT name FROM scene_category ORDER BY name;

-- name: serve_vocabulary_materials
SELECT name FROM material ORDER BY name;

-- name: serve_vocabulary_visual_textures
SELECT name FROM visual_texture ORDER BY name;

-- name: serve_vocabulary_tactile_textures
SELECT name FROM tactile_texture ORDER BY name;

-- name: serve_vocabulary_classes
SELECT name FROM class ORDER BY idx;

-- name: serve_mesh_labels
SELECT face_id, object_id, room_id FROM face_segment;
