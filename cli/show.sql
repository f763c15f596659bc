-- Statements of sg3d show, sql and mask (people's lookups).

-- name: show_object
SELECT o.id, o.class, round(o.score, 3) AS score, o.source, o.room_id,
       r.name AS room, r.scene_category AS room_category,
       round(o.location_x, 3) AS x, round(o.location_y, 3) AS y, round(o.location_z, 3) AS z,
       round(o.size_x, 3) AS size_x, round(o.size_y, 3) AS size_y, round(o.size_z, 3) AS size_z,
       round(o.volume, 4) AS volume_m3, round(o.floor_area, 4) AS floor_area_m2,
       round(o.surface_area, 4) AS surface_m2, o.voxel_count, o.material, o.visual_texture,
       o.tactile_texture,
       (SELECT count(*) FROM face_segment f WHERE f.object_id = o.id) AS faces,
       (SELECT group_concat(affordance, ', ') FROM class_affordance a WHERE a.class = o.class)
         AS affordances
FROM object o LEFT JOIN room r ON r.id = o.room_id WHERE o.id = ?1;

-- name: show_object_same_room
SELECT s.other_id AS object, o.class FROM same_parent_room s JOIN object o ON o.id = s.other_id
WHERE s.object_id = ?1 ORDER BY s.other_id;

-- name: show_object_nearest
SELECT r.object, o.class, round(r.surface_distance, 3) AS surface_distance_m
FROM object_relation r JOIN object o ON o.id = r.object
WHERE r.subject = ?1 AND r.surface_distance IS NOT NULL
ORDER BY r.surface_distance, r.object LIMIT 5;

-- name: show_object_support
SELECT p.predicate, p.object, o.class, round(p.value, 3) AS gap_m
FROM object_predicate p JOIN object o ON o.id = p.object
WHERE p.subject = ?1 AND p.predicate IN ('on', 'supports', 'inside', 'contains')
ORDER BY p.predicate, p.object;

-- name: show_object_magnitude
SELECT relation, count(*) AS objects, round(min(volume_ratio), 3) AS min_volume_ratio,
       round(max(volume_ratio), 3) AS max_volume_ratio
FROM relative_magnitude WHERE object_id = ?1 GROUP BY relation ORDER BY relation;

-- name: show_object_visibility
SELECT visible_pixels, amodal_pixels, round(occluded_fraction, 3) AS occluded,
       round(truncated_fraction, 3) AS truncated, bbox_x, bbox_y, bbox_w, bbox_h
FROM visibility(?2) WHERE object_id = ?1;

-- name: show_object_occluded_by
SELECT v.occluder AS object, o.class, round(v.fraction, 3) AS fraction_hidden
FROM occlusion(?2) v JOIN object o ON o.id = v.occluder WHERE v.occludee = ?1
ORDER BY v.fraction DESC;

-- name: show_object_occludes
SELECT v.occludee AS object, o.class, round(v.fraction, 3) AS fraction_hidden
FROM occlusion(?2) v JOIN object o ON o.id = v.occludee WHERE v.occluder = ?1
ORDER BY v.fraction DESC;

-- name: show_object_spatial
-- "this object is … of other", among the objects the camera sees.
SELECT r.object AS other, o.class, group_concat(r.predicate, ', ') AS relations
FROM spatial_relation(?2) r JOIN object o ON o.id = r.object
WHERE r.subject = ?1 AND r.predicate IN ('left of', 'right of', 'in front of', 'behind',
                                         'above', 'below')
GROUP BY r.object ORDER BY r.object;

-- name: show_room
SELECT r.id, r.name, r.source, f.number AS floor, r.scene_category,
       round(r.scene_category_confidence, 3) AS confidence, r.scene_category_source,
       round(r.floor_area, 3) AS floor_area_m2, round(r.volume, 3) AS volume_m3,
       round(r.size_x, 3) AS size_x, round(r.size_y, 3) AS size_y, round(r.size_z, 3) AS size_z,
       r.voxel_count, (SELECT count(*) FROM face_segment s WHERE s.room_id = r.id) AS faces
FROM room r LEFT JOIN floor f ON f.id = r.floor_id WHERE r.id = ?1;

-- name: show_room_objects
SELECT class, count(*) AS objects, group_concat(id, ' ') AS ids FROM object WHERE room_id = ?1
GROUP BY class ORDER BY objects DESC, class;

-- name: show_room_cameras
SELECT id, name, projection FROM camera WHERE room_id = ?1 ORDER BY id;

-- name: show_room_magnitude
SELECT m.other_id AS room, r.name, r.scene_category, round(m.floor_area_ratio, 3) AS floor_area_ratio,
       m.relation
FROM room_relative_magnitude m JOIN room r ON r.id = m.other_id WHERE m.room_id = ?1
ORDER BY m.other_id;

-- name: show_camera
SELECT c.id, c.name, c.modality, c.projection, c.width, c.height, round(c.fov_h, 2) AS fov_h,
       round(c.fov_v, 2) AS fov_v, round(c.px, 3) AS x, round(c.py, 3) AS y, round(c.pz, 3) AS z,
       c.room_id, r.name AS room
FROM camera c LEFT JOIN room r ON r.id = c.room_id WHERE c.id = ?1;

-- name: show_camera_visible
SELECT v.object_id AS object, v.class, v.visible_pixels, round(v.occluded_fraction, 3) AS occluded,
       round(v.truncated_fraction, 3) AS truncated
FROM visibility(?1) v WHERE v.visible_pixels > 0 ORDER BY v.visible_pixels DESC;

-- name: mask_png
SELECT amodal_mask(?1, ?2, ?3, 'png');
