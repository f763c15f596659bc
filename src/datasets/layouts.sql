-- Statements of the layout writers (layouts.cc): a synthetic building's truth, read from its
-- gt.db to be written as a dataset's annotations.

-- name: layout_objects
-- The ground truth's objects, for a synthetic building written in a dataset's layout.
SELECT id, class, coalesce(room_id, 0), coalesce(material, ''), location_x, location_y,
       location_z, size_x, size_y, size_z
FROM object ORDER BY id;

-- name: layout_rooms
SELECT id, coalesce(scene_category, ''), location_x, location_y, location_z, size_x, size_y,
       size_z, coalesce(floor_area, 0)
FROM room ORDER BY id;

-- name: layout_camera_rooms
SELECT name, coalesce(room_id, 0) FROM camera ORDER BY id;
