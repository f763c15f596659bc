-- Statements of the layout writers (layouts.cc): a synthetic building's truth, read from its
-- gt.db to be written as a dataset's annotations.

-- name: layout_objects
-- The ground truth's objects, for a synthetic building written in a dataset's layout.
SELECT id, class, coalesce(room_id, 0), coalesce(material, ''), location_x, location_y,
       location_z, size_x, size_y, size_z, volume, floor_area, surface_area,
       (SELECT group_concat(affordance, '|') FROM class_affordance a WHERE a.class = object.class)
FROM object ORDER BY id;

-- name: layout_rooms
SELECT id, coalesce(scene_category, ''), location_x, location_y, location_z, size_x, size_y,
       size_z, coalesce(floor_area, 0), volume
FROM room ORDER BY id;

-- name: layout_voxels
-- The truth's voxel occupancy (the attributes stage): each cell's centre, m, world frame.
SELECT v.node_type, v.node_id, (v.i + 0.5) * g.voxel_size, (v.j + 0.5) * g.voxel_size,
       (v.k + 0.5) * g.voxel_size
FROM voxel v, voxel_grid g ORDER BY v.node_type, v.node_id, v.i, v.j, v.k;

-- name: layout_camera_rooms
SELECT name, coalesce(room_id, 0) FROM camera ORDER BY id;
