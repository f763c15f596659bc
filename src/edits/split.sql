-- Statements of edits/split.cc: splitting faces off an object by hand, and undoing it.

-- name: split_object
SELECT class FROM object WHERE id = ?1;

-- name: split_faces_of
SELECT face_id FROM face_segment WHERE object_id = ?1 ORDER BY face_id;

-- name: split_class_exists
SELECT 1 FROM class WHERE name = ?1;

-- name: split_snapshot
-- What undoing a split of object ?1 needs: its faces, instances (?2) and measures from before.
SELECT json_object(
  'faces', (SELECT json_group_array(face_id) FROM
    (SELECT face_id FROM face_segment WHERE object_id = ?1 ORDER BY face_id)),
  'instances', json(?2),  -- snapshot_instances of the object
  'kept', (SELECT json_object('location_x', location_x, 'location_y', location_y,
      'location_z', location_z, 'size_x', size_x, 'size_y', size_y, 'size_z', size_z,
      'surface_area', surface_area, 'room_id', room_id) FROM object WHERE id = ?1));

-- name: split_insert_object
-- The new object: the split one's building, room, score, views and source, its own class and
-- box (centre ?4..?6, extents ?7..?9, m) and surface area (?10, m²).
INSERT INTO object (id, building_id, room_id, class, score, source, views, location_x,
                    location_y, location_z, size_x, size_y, size_z, surface_area)
SELECT ?2, building_id, room_id, ?3, score, source, views, ?4, ?5, ?6, ?7, ?8, ?9, ?10
FROM object WHERE id = ?1;

-- name: split_move_face
UPDATE face_segment SET object_id = ?2 WHERE face_id = ?1;

-- name: split_update_measures
-- An object's box and surface area from its faces, and the room holding most of them.
UPDATE object SET location_x = ?2, location_y = ?3, location_z = ?4, size_x = ?5, size_y = ?6,
  size_z = ?7, surface_area = ?8,
  room_id = coalesce((SELECT room_id FROM face_segment WHERE object_id = ?1
                       AND room_id IS NOT NULL GROUP BY room_id
                       ORDER BY count(*) DESC, room_id LIMIT 1), room_id)
WHERE id = ?1;

-- name: split_instances
SELECT i.id, i.camera_id, i.stage, i.score, i.mask_rle, c.width, c.height
FROM pano_instance i JOIN camera c ON c.id = i.camera_id WHERE i.object_id = ?1 ORDER BY i.id;

-- name: split_update_instance
UPDATE pano_instance SET area = ?2, bbox_x = ?3, bbox_y = ?4, bbox_w = ?5, bbox_h = ?6,
  mask_rle = ?7 WHERE id = ?1;

-- name: split_delete_instance
DELETE FROM pano_instance WHERE id = ?1;

-- name: split_insert_instance
INSERT INTO pano_instance (camera_id, stage, class, score, area, bbox_x, bbox_y, bbox_w,
                           bbox_h, mask_rle, object_id)
VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11);

-- name: split_record_change
INSERT INTO manual_change (table_name, row_id, column, old_value, new_value, changed_by)
VALUES ('object', ?1, 'split', ?2, ?3, ?4);

-- name: split_insert_split
INSERT INTO object_split (change_id, object_id, new_id, snapshot) VALUES (?1, ?2, ?3, ?4);

-- name: split_is_undo
-- Whether change ?1 is the undo of a split (its new_value is NULL).
SELECT new_value IS NULL FROM manual_change WHERE id = ?1 AND column = 'split';

-- name: split_in_force
-- A split in force, whether both objects are there, and the latest merge or split in force
-- that involves either.
SELECT s.object_id, s.new_id, s.snapshot,
       EXISTS (SELECT 1 FROM object WHERE id = s.object_id),
       EXISTS (SELECT 1 FROM object WHERE id = s.new_id),
       max((SELECT coalesce(max(change_id), 0) FROM object_split l
             WHERE s.object_id IN (l.object_id, l.new_id) OR s.new_id IN (l.object_id, l.new_id)),
           (SELECT coalesce(max(change_id), 0) FROM object_merge m
             WHERE s.object_id IN (m.object_id, m.merged_id) OR s.new_id IN (m.object_id, m.merged_id)))
FROM object_split s WHERE s.change_id = ?1;

-- name: split_restore
-- ?1: the snapshot, ?2: the split object, ?3: the new one. The new object's pixels and faces
-- go back, the split object's measures are as they were, the new object goes (then
-- restore_snapshot_rows, edits/merge.h: the split object's instances).
DELETE FROM pano_instance WHERE object_id = ?3;
UPDATE face_segment SET object_id = ?2 WHERE object_id = ?3;
UPDATE object SET location_x = ?1 ->> '$.kept.location_x', location_y = ?1 ->> '$.kept.location_y',
  location_z = ?1 ->> '$.kept.location_z', size_x = ?1 ->> '$.kept.size_x',
  size_y = ?1 ->> '$.kept.size_y', size_z = ?1 ->> '$.kept.size_z',
  surface_area = ?1 ->> '$.kept.surface_area', room_id = ?1 ->> '$.kept.room_id'
WHERE id = ?2;
DELETE FROM voxel WHERE node_type = 'object' AND node_id = ?3;
DELETE FROM attribute WHERE node_type = 'object' AND node_id = ?3;
DELETE FROM object WHERE id = ?3;

-- name: split_delete_split
DELETE FROM object_split WHERE change_id = ?1;
