-- Statements of sg3d export (docs/EXPORT.md).

-- name: export_categories
SELECT id, name, supercategory FROM class ORDER BY id;

-- name: export_objects
-- Every object with its COCO category id and index, score, parent room and the room's category,
-- material and review: the columns in the order of export.cc's ObjectInfo (after the id).
SELECT o.id, o.class, o.source, c.id, c.idx, coalesce(o.score, 1.0), o.room_id,
       coalesce(r.scene_category, ''), coalesce(o.material, ''), coalesce(o.review, '')
FROM object o JOIN class c ON c.name = o.class LEFT JOIN room r ON r.id = o.room_id
ORDER BY o.id;

-- name: export_camera_rooms
SELECT c.id, c.room_id, coalesce(r.scene_category, '')
FROM camera c LEFT JOIN room r ON r.id = c.room_id;

-- name: export_materials
SELECT name FROM material ORDER BY name;

-- name: graph_buildings
-- The graph's nodes (graph_json.cc): every column, read by name.
SELECT * FROM building ORDER BY id;

-- name: graph_classes
-- The COCO classes by id: the Spark-DSG graph's object labelspace.
SELECT id, name FROM class ORDER BY id;

-- name: graph_floors
SELECT * FROM floor ORDER BY id;

-- name: graph_rooms
SELECT * FROM room ORDER BY id;

-- name: graph_objects
SELECT * FROM object ORDER BY id;

-- name: graph_cameras
SELECT * FROM camera ORDER BY id;

-- name: graph_object_pairs
-- The pair columns first: a, b.
SELECT object_a, object_b, * FROM object_pair ORDER BY object_a, object_b;

-- name: graph_room_pairs
SELECT room_a, room_b, * FROM room_pair ORDER BY room_a, room_b;

-- name: export_crops
-- Per object, the camera whose final instance of it (project stage; ground_truth in a gt.db)
-- is largest, a panorama before a posed pinhole image, and its box: where its verification
-- view is made (--views crops; resampled from a panorama, a tile of a pinhole image).
SELECT o.id, (SELECT p.camera_id FROM pano_instance p JOIN camera c ON c.id = p.camera_id
              WHERE p.object_id = o.id AND p.stage IN ('project', 'ground_truth')
              ORDER BY c.projection = 'equirectangular' DESC, p.area DESC, p.camera_id
              LIMIT 1) AS camera,
       b.min_x, b.min_y, b.min_z, b.max_x, b.max_y, b.max_z
FROM object o JOIN object_box b ON b.id = o.id WHERE camera IS NOT NULL ORDER BY o.id;

-- name: export_crops_every
-- Per object, every camera with a final instance of it, and its box (--views crops:...,every).
SELECT DISTINCT o.id, p.camera_id, b.min_x, b.min_y, b.min_z, b.max_x, b.max_y, b.max_z
FROM object o JOIN object_box b ON b.id = o.id
JOIN pano_instance p ON p.object_id = o.id AND p.stage IN ('project', 'ground_truth')
ORDER BY o.id, p.camera_id;
