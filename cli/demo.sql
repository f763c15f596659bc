-- The demo's summary and the questions it answers (sg3d demo). Each block's comment is the
-- question as printed.

-- name: demo_rooms_by_category
-- Rooms by scene category
SELECT scene_category, count(*) AS rooms, round(sum(floor_area), 1) AS floor_area_m2,
       round(avg(scene_category_confidence), 2) AS mean_confidence
FROM room GROUP BY scene_category ORDER BY rooms DESC, scene_category;

-- name: demo_attach_truth
ATTACH DATABASE ?1 AS gt;

-- name: demo_detach_truth
DETACH DATABASE gt;

-- name: demo_objects_by_class
-- Objects by class (truth: the synthetic building's ground truth, attached as gt)
WITH p AS (SELECT class, count(*) AS n, sum(volume) AS v FROM main.object GROUP BY class),
     g AS (SELECT class, count(*) AS n FROM gt.object GROUP BY class)
SELECT c.class, coalesce(p.n, 0) AS objects, coalesce(g.n, 0) AS truth,
       round(p.v, 2) AS volume_m3
FROM (SELECT class FROM p UNION SELECT class FROM g) c
LEFT JOIN p ON p.class = c.class LEFT JOIN g ON g.class = c.class
ORDER BY objects DESC, truth DESC, c.class;

-- name: demo_relationship_counts
-- Stored relationships
SELECT 'parent building (R,B)' AS relationship, count(*) AS count FROM room
UNION ALL SELECT 'parent space (O,R)', count(*) FROM object WHERE room_id IS NOT NULL
UNION ALL SELECT 'parent space (C,R)', count(*) FROM camera WHERE room_id IS NOT NULL
UNION ALL SELECT 'same parent room (O,O,R)', count(*) FROM same_parent_room
UNION ALL SELECT 'relative magnitude (O,O)', count(*) FROM relative_magnitude
UNION ALL SELECT 'relative magnitude (R,R)', count(*) FROM room_relative_magnitude;

-- name: demo_rooms_with_bed
-- Which rooms hold a bed?
SELECT r.id AS room, r.name, r.scene_category, count(o.id) AS beds
FROM room r JOIN object o ON o.room_id = r.id AND o.class = 'bed'
GROUP BY r.id ORDER BY r.id;

-- name: demo_larger_than_couch
-- Which objects are larger (by volume) than the most confident couch?
SELECT m.object_id AS object, o.class, round(o.volume, 2) AS volume_m3,
       round(m.volume_ratio, 1) AS times_the_couch
FROM relative_magnitude m JOIN object o ON o.id = m.object_id
WHERE m.other_id = (SELECT id FROM object WHERE class = 'couch' ORDER BY score DESC LIMIT 1)
  AND m.relation = 'larger'
ORDER BY o.volume DESC LIMIT 10;

-- name: demo_chairs_per_dining_room
-- How many chairs does each dining room hold?
SELECT r.id AS room, r.name, count(o.id) AS chairs
FROM room r LEFT JOIN object o ON o.room_id = r.id AND o.class = 'chair'
WHERE r.scene_category = 'dining_room'
GROUP BY r.id ORDER BY r.id;

-- name: demo_floor_numbers
SELECT number FROM floor ORDER BY number;

-- name: demo_first_panorama
SELECT id, name FROM camera WHERE projection = 'equirectangular' ORDER BY id LIMIT 1;

-- name: demo_camera_sees
-- What does camera 1 see? (query layer: one ray cast, computed now, not stored)
SELECT object_id AS object, class, visible_pixels, round(occluded_fraction, 2) AS occluded
FROM visibility(1) WHERE visible_pixels > 0 ORDER BY visible_pixels DESC LIMIT 8;

-- name: demo_what_hides_what
-- In camera 1, which visible objects hide most of another visible object?
SELECT o.occluder, a.class AS occluder_class, o.occludee, b.class AS occludee_class,
       round(o.fraction, 2) AS hidden
FROM occlusion(1) o JOIN object a ON a.id = o.occluder JOIN object b ON b.id = o.occludee
WHERE o.occludee IN (SELECT object_id FROM visibility(1) WHERE visible_pixels > 0)
  AND o.occluder IN (SELECT object_id FROM visibility(1) WHERE visible_pixels > 0)
ORDER BY o.fraction DESC LIMIT 5;
