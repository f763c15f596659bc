-- Statements of edits/merge.cc: merging two objects or two rooms by hand, and undoing it. Rows are
-- kept as JSON (SQLite's json_object) in object_merge.snapshot / room_merge.snapshot; an undo
-- puts them back column for column.

-- name: merge_object_exists
SELECT building_id FROM object WHERE id = ?1;

-- name: merge_room_exists
SELECT building_id, floor_id FROM room WHERE id = ?1;

-- name: snapshot_instances
-- The pano_instance rows of the objects in ?1 (a JSON array of ids), column for column: the one
-- list of the columns a merge's or a split's snapshot holds (restore_snapshot_rows puts them
-- back).
SELECT json_group_array(json_object(
      'id', id, 'camera_id', camera_id, 'stage', stage, 'class', class, 'score', score,
      'area', area, 'bbox_x', bbox_x, 'bbox_y', bbox_y, 'bbox_w', bbox_w, 'bbox_h', bbox_h,
      'mask_rle', mask_rle, 'object_id', object_id))
FROM pano_instance WHERE object_id IN (SELECT value FROM json_each(?1));

-- name: merge_object_snapshot
-- What undoing a merge of object ?2 into ?1 needs: the merged row, the kept columns the merge
-- changes, both face sets, and the instances (?3) and user attributes that move.
SELECT json_object(
  'merged', (SELECT json_object(
      'id', id, 'building_id', building_id, 'room_id', room_id, 'class', class, 'score', score,
      'source', source, 'location_x', location_x, 'location_y', location_y,
      'location_z', location_z, 'size_x', size_x, 'size_y', size_y, 'size_z', size_z,
      'obb_center_x', obb_center_x, 'obb_center_y', obb_center_y, 'obb_center_z', obb_center_z,
      'obb_size_x', obb_size_x, 'obb_size_y', obb_size_y, 'obb_size_z', obb_size_z,
      'obb_qw', obb_qw, 'obb_qx', obb_qx, 'obb_qy', obb_qy, 'obb_qz', obb_qz, 'volume', volume,
      'floor_area', floor_area, 'surface_area', surface_area, 'voxel_count', voxel_count,
      'material', material, 'visual_texture', visual_texture, 'tactile_texture', tactile_texture,
      'views', views, 'review', review, 'verified_at', verified_at)
    FROM object WHERE id = ?2),
  'kept', (SELECT json_object('score', score, 'views', views, 'room_id', room_id)
    FROM object WHERE id = ?1),
  'kept_faces', (SELECT json_group_array(face_id) FROM
    (SELECT face_id FROM face_segment WHERE object_id = ?1 ORDER BY face_id)),
  'merged_faces', (SELECT json_group_array(face_id) FROM
    (SELECT face_id FROM face_segment WHERE object_id = ?2 ORDER BY face_id)),
  'instances', json(?3),  -- snapshot_instances of both
  'attributes', (SELECT json_group_array(json_object(
      'id', id, 'node_type', node_type, 'node_id', node_id, 'key', key, 'value', value,
      'source', source, 'created_at', created_at))
    FROM attribute WHERE node_type = 'object' AND node_id = ?2),
  'inner', (SELECT json_group_array(change_id) FROM object_merge WHERE object_id = ?2));

-- name: merge_room_snapshot
-- The same for room ?2 merged into room ?1; its objects and cameras are its children that move.
SELECT json_object(
  'merged', (SELECT json_object(
      'id', id, 'building_id', building_id, 'floor_id', floor_id, 'name', name,
      'scene_category', scene_category,
      'scene_category_confidence', scene_category_confidence,
      'scene_category_source', scene_category_source, 'source', source,
      'floor_area', floor_area, 'location_x', location_x, 'location_y', location_y,
      'location_z', location_z, 'size_x', size_x, 'size_y', size_y, 'size_z', size_z,
      'volume', volume, 'voxel_count', voxel_count)
    FROM room WHERE id = ?2),
  'kept', json_object(),
  'kept_faces', (SELECT json_group_array(face_id) FROM
    (SELECT face_id FROM face_segment WHERE room_id = ?1 ORDER BY face_id)),
  'merged_faces', (SELECT json_group_array(face_id) FROM
    (SELECT face_id FROM face_segment WHERE room_id = ?2 ORDER BY face_id)),
  'objects', (SELECT json_group_array(id) FROM object WHERE room_id = ?2),
  'cameras', (SELECT json_group_array(id) FROM camera WHERE room_id = ?2),
  'attributes', (SELECT json_group_array(json_object(
      'id', id, 'node_type', node_type, 'node_id', node_id, 'key', key, 'value', value,
      'source', source, 'created_at', created_at))
    FROM attribute WHERE node_type = 'room' AND node_id = ?2),
  'inner', (SELECT json_group_array(change_id) FROM room_merge WHERE room_id = ?2));

-- name: merge_object_instances
-- The merged object's instances, each with the kept object's instance of the same panorama and
-- stage (NULLs when it has none): its id, mask and score.
SELECT m.id, m.camera_id, m.stage, m.score, m.mask_rle, c.width, c.height,
       k.id, k.mask_rle, k.score
FROM pano_instance m JOIN camera c ON c.id = m.camera_id
LEFT JOIN pano_instance k ON k.id = (SELECT x.id FROM pano_instance x WHERE x.object_id = ?1
                                       AND x.camera_id = m.camera_id AND x.stage = m.stage
                                     ORDER BY x.id LIMIT 1)
WHERE m.object_id = ?2 ORDER BY m.id;

-- name: merge_unite_instance
UPDATE pano_instance SET score = ?2, area = ?3, bbox_x = ?4, bbox_y = ?5, bbox_w = ?6,
  bbox_h = ?7, mask_rle = ?8 WHERE id = ?1;

-- name: merge_delete_instance
DELETE FROM pano_instance WHERE id = ?1;

-- name: merge_move_instance
-- An instance of the merged object where the kept one has none: it becomes the kept one's.
UPDATE pano_instance SET object_id = ?2, class = (SELECT class FROM object WHERE id = ?2)
WHERE id = ?1;

-- name: merge_move_object_faces
UPDATE face_segment SET object_id = ?1 WHERE object_id = ?2;

-- name: merge_move_room_faces
UPDATE face_segment SET room_id = ?1 WHERE room_id = ?2;

-- name: merge_update_kept_object
-- The united object ?1 (before merged object ?2 goes): the better score of the two, the more
-- views (the panoramas that saw either are at least as many), the room that holds most of its
-- faces.
UPDATE object SET
  score = (SELECT max(coalesce(object.score, m.score), coalesce(m.score, object.score))
           FROM object m WHERE m.id = ?2),
  views = (SELECT max(coalesce(object.views, m.views), coalesce(m.views, object.views))
           FROM object m WHERE m.id = ?2),
  room_id = coalesce((SELECT room_id FROM face_segment WHERE object_id = ?1
                       AND room_id IS NOT NULL GROUP BY room_id
                       ORDER BY count(*) DESC, room_id LIMIT 1), room_id)
WHERE id = ?1;

-- name: merge_move_room_children
UPDATE object SET room_id = ?1 WHERE room_id = ?2;
UPDATE camera SET room_id = ?1 WHERE room_id = ?2;

-- name: merge_delete_object
DELETE FROM voxel WHERE node_type = 'object' AND node_id = ?1;
DELETE FROM attribute WHERE node_type = 'object' AND node_id = ?1;
UPDATE object_merge SET object_id = ?2 WHERE object_id = ?1;
DELETE FROM object WHERE id = ?1;

-- name: merge_delete_room
DELETE FROM voxel WHERE node_type = 'room' AND node_id = ?1;
DELETE FROM attribute WHERE node_type = 'room' AND node_id = ?1;
UPDATE room_merge SET room_id = ?2 WHERE room_id = ?1;
DELETE FROM room WHERE id = ?1;

-- name: merge_record_change
INSERT INTO manual_change (table_name, row_id, column, old_value, new_value, changed_by)
VALUES (?1, ?2, 'merge', ?3, ?4, ?5);

-- name: merge_insert_object_merge
INSERT INTO object_merge (change_id, object_id, merged_id, snapshot) VALUES (?1, ?2, ?3, ?4);

-- name: merge_insert_room_merge
INSERT INTO room_merge (change_id, room_id, merged_id, snapshot) VALUES (?1, ?2, ?3, ?4);

-- name: merge_change
SELECT table_name, row_id, column, old_value, new_value FROM manual_change WHERE id = ?1;

-- name: merge_object_in_force
-- A merge in force, the latest merge or split in force that involves the kept object, and
-- whether that object is there (a rerun may be replacing it).
SELECT object_id, merged_id, snapshot,
       max((SELECT max(change_id) FROM object_merge l
             WHERE m.object_id IN (l.object_id, l.merged_id)),
           (SELECT coalesce(max(change_id), 0) FROM object_split s
             WHERE m.object_id IN (s.object_id, s.new_id))),
       EXISTS (SELECT 1 FROM object o WHERE o.id = m.object_id)
FROM object_merge m WHERE change_id = ?1;

-- name: merge_room_in_force
SELECT room_id, merged_id, snapshot,
       (SELECT max(change_id) FROM room_merge l WHERE m.room_id IN (l.room_id, l.merged_id)),
       EXISTS (SELECT 1 FROM room r WHERE r.id = m.room_id)
FROM room_merge m WHERE change_id = ?1;

-- name: merge_restore_object
-- ?1: the snapshot. The merged row, its faces, the kept row's changed columns and the merges it
-- held (then restore_snapshot_rows: the instances of both and the merged row's attributes).
INSERT INTO object (id, building_id, room_id, class, score, source, location_x, location_y,
  location_z, size_x, size_y, size_z, obb_center_x, obb_center_y, obb_center_z, obb_size_x,
  obb_size_y, obb_size_z, obb_qw, obb_qx, obb_qy, obb_qz, volume, floor_area, surface_area,
  voxel_count, material, visual_texture, tactile_texture, views, review, verified_at)
SELECT j ->> 'id', j ->> 'building_id', j ->> 'room_id', j ->> 'class', j ->> 'score',
  j ->> 'source', j ->> 'location_x', j ->> 'location_y', j ->> 'location_z', j ->> 'size_x',
  j ->> 'size_y', j ->> 'size_z', j ->> 'obb_center_x', j ->> 'obb_center_y',
  j ->> 'obb_center_z', j ->> 'obb_size_x', j ->> 'obb_size_y', j ->> 'obb_size_z',
  j ->> 'obb_qw', j ->> 'obb_qx', j ->> 'obb_qy', j ->> 'obb_qz', j ->> 'volume',
  j ->> 'floor_area', j ->> 'surface_area', j ->> 'voxel_count', j ->> 'material',
  j ->> 'visual_texture', j ->> 'tactile_texture', j ->> 'views', j ->> 'review',
  j ->> 'verified_at'
FROM (SELECT ?1 -> 'merged' AS j);
UPDATE face_segment SET object_id = ?1 ->> '$.merged.id'
WHERE object_id = ?2 AND face_id IN (SELECT value FROM json_each(?1, '$.merged_faces'));
UPDATE object SET score = ?1 ->> '$.kept.score', views = ?1 ->> '$.kept.views',
  room_id = ?1 ->> '$.kept.room_id' WHERE id = ?2;
UPDATE object_merge SET object_id = ?1 ->> '$.merged.id'
WHERE change_id IN (SELECT value FROM json_each(?1, '$.inner'));

-- name: merge_restore_room
INSERT INTO room (id, building_id, floor_id, name, scene_category, scene_category_confidence,
  scene_category_source, source, floor_area, location_x, location_y, location_z, size_x, size_y,
  size_z, volume, voxel_count)
SELECT j ->> 'id', j ->> 'building_id', j ->> 'floor_id', j ->> 'name', j ->> 'scene_category',
  j ->> 'scene_category_confidence', j ->> 'scene_category_source', j ->> 'source',
  j ->> 'floor_area', j ->> 'location_x', j ->> 'location_y', j ->> 'location_z',
  j ->> 'size_x', j ->> 'size_y', j ->> 'size_z', j ->> 'volume', j ->> 'voxel_count'
FROM (SELECT ?1 -> 'merged' AS j);
UPDATE face_segment SET room_id = ?1 ->> '$.merged.id'
WHERE room_id = ?2 AND face_id IN (SELECT value FROM json_each(?1, '$.merged_faces'));
UPDATE object SET room_id = ?1 ->> '$.merged.id'
WHERE room_id = ?2 AND id IN (SELECT value FROM json_each(?1, '$.objects'));
UPDATE camera SET room_id = ?1 ->> '$.merged.id'
WHERE room_id = ?2 AND id IN (SELECT value FROM json_each(?1, '$.cameras'));
UPDATE room_merge SET room_id = ?1 ->> '$.merged.id'
WHERE change_id IN (SELECT value FROM json_each(?1, '$.inner'));

-- name: restore_snapshot_rows
-- The pano_instance and attribute rows of a merge's or a split's snapshot (?1), as they were,
-- ids included.
INSERT OR REPLACE INTO pano_instance (id, camera_id, stage, class, score, area, bbox_x, bbox_y,
  bbox_w, bbox_h, mask_rle, object_id)
SELECT value ->> 'id', value ->> 'camera_id', value ->> 'stage', value ->> 'class',
  value ->> 'score', value ->> 'area', value ->> 'bbox_x', value ->> 'bbox_y', value ->> 'bbox_w',
  value ->> 'bbox_h', value ->> 'mask_rle', value ->> 'object_id'
FROM json_each(?1, '$.instances');
INSERT INTO attribute (id, node_type, node_id, key, value, source, created_at)
SELECT value ->> 'id', value ->> 'node_type', value ->> 'node_id', value ->> 'key',
  value ->> 'value', value ->> 'source', value ->> 'created_at'
FROM json_each(?1, '$.attributes');

-- name: merge_delete_object_merge
DELETE FROM object_merge WHERE change_id = ?1;

-- name: merge_delete_room_merge
DELETE FROM room_merge WHERE change_id = ?1;

-- name: merges_object
-- The merges in force on automatic objects, or on objects a rerun has deleted (the merge waits
-- for the new ones), oldest first, with who made them.
SELECT m.change_id, c.changed_by, m.snapshot FROM object_merge m
JOIN manual_change c ON c.id = m.change_id LEFT JOIN object o ON o.id = m.object_id
WHERE o.id IS NULL OR o.source = 'automatic' ORDER BY m.change_id;

-- name: merges_room
SELECT m.change_id, c.changed_by, m.snapshot FROM room_merge m
JOIN manual_change c ON c.id = m.change_id LEFT JOIN room r ON r.id = m.room_id
WHERE r.id IS NULL OR r.source = 'automatic' ORDER BY m.change_id;

-- name: carried_edits
-- What people set on the nodes of type ?1 a rerun replaced (carried_edit, filled by the clear
-- statements of the project and rooms stages), oldest first.
SELECT old_id, faces, class, review, verified_at, scene_category, name, changed_by FROM carried_edit
WHERE node_type = ?1 ORDER BY id;

-- name: drop_carried_edits
DELETE FROM carried_edit WHERE node_type = ?1;

-- name: merge_splits
-- The splits in force on automatic objects, or on objects a rerun has deleted (the split waits
-- for the new ones), oldest first, with who made them (edits/split.h makes them).
SELECT s.change_id, c.changed_by, s.snapshot FROM object_split s
JOIN manual_change c ON c.id = s.change_id LEFT JOIN object o ON o.id = s.object_id
WHERE o.id IS NULL OR o.source = 'automatic' ORDER BY s.change_id;

-- name: merge_delete_split
DELETE FROM object_split WHERE change_id = ?1;
