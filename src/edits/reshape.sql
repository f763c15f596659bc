-- Statements of edits/reshape.cc: a person's own mask for an object, an object added by hand,
-- and their undo.

-- name: reshape_object
SELECT class, score, source FROM object WHERE id = ?1;

-- name: reshape_class_exists
SELECT 1 FROM class WHERE name = ?1;

-- name: reshape_faces_of
SELECT face_id FROM face_segment WHERE object_id = ?1 ORDER BY face_id;

-- name: reshape_face_owner
SELECT object_id FROM face_segment WHERE face_id = ?1;

-- name: reshape_face_count
SELECT count(*) FROM face_segment WHERE object_id = ?1;

-- name: reshape_measures
-- The columns of object ?1 a reshape changes, as its snapshot holds them.
SELECT json_object('id', id, 'location_x', location_x, 'location_y', location_y,
    'location_z', location_z, 'size_x', size_x, 'size_y', size_y, 'size_z', size_z,
    'surface_area', surface_area, 'room_id', room_id, 'views', views)
FROM object WHERE id = ?1;

-- name: reshape_insert_object
-- An added object: the building's, of class ?2, source 'manual', score 1 and accepted (a person
-- drew it and named it); its box, room and views follow from its faces.
INSERT INTO object (id, building_id, class, score, source, views, review, verified_at)
VALUES (?1, (SELECT id FROM building ORDER BY id LIMIT 1), ?2, 1, 'manual', 0, 'accepted',
        strftime('%Y-%m-%dT%H:%M:%SZ', 'now'));

-- name: reshape_set_face
INSERT INTO face_segment (face_id, object_id) VALUES (?1, ?2)
ON CONFLICT (face_id) DO UPDATE SET object_id = excluded.object_id;

-- name: reshape_project_instances
-- The 'project' instances of object ?1 in camera ?2 (the back-projection a reshape casts again).
DELETE FROM pano_instance WHERE object_id = ?1 AND camera_id = ?2 AND stage = 'project';

-- name: reshape_insert_instance
INSERT INTO pano_instance (camera_id, stage, class, score, area, bbox_x, bbox_y, bbox_w,
                           bbox_h, mask_rle, object_id)
SELECT ?1, 'project', class, score, ?2, ?3, ?4, ?5, ?6, ?7, id FROM object WHERE id = ?8;

-- name: reshape_count_views
-- An added object's views: the cameras with a final instance of it.
UPDATE object SET views = (SELECT count(DISTINCT camera_id) FROM pano_instance
                           WHERE object_id = ?1 AND stage = 'project')
WHERE id = ?1;

-- name: reshape_record_change
-- column 'mask' or 'add'; old_value/new_value: the object's face counts before and after (an
-- undo: the undone change's id as old_value, new_value NULL).
INSERT INTO manual_change (table_name, row_id, column, old_value, new_value, changed_by)
VALUES ('object', ?1, ?2, ?3, ?4, ?5);

-- name: reshape_insert_reshape
INSERT INTO object_reshape (change_id, object_id, added, objects, snapshot)
VALUES (?1, ?2, ?3, ?4, ?5);

-- name: reshape_in_force
-- A reshape in force: its object, whether the change added it, the objects it changed and its
-- snapshot; how many of those objects are gone; the latest merge, split or reshape in force
-- that involves any of them.
SELECT r.object_id, r.added, r.objects, r.snapshot, (SELECT column FROM manual_change
                                                      WHERE id = r.change_id),
       (SELECT count(*) FROM json_each(r.objects) j
         WHERE NOT EXISTS (SELECT 1 FROM object o WHERE o.id = j.value)),
       max((SELECT coalesce(max(l.change_id), 0) FROM object_split l, json_each(r.objects) j
             WHERE j.value IN (l.object_id, l.new_id)),
           (SELECT coalesce(max(m.change_id), 0) FROM object_merge m, json_each(r.objects) j
             WHERE j.value IN (m.object_id, m.merged_id)),
           (SELECT coalesce(max(s.change_id), 0) FROM object_reshape s, json_each(s.objects) a,
                   json_each(r.objects) j WHERE a.value = j.value))
FROM object_reshape r WHERE r.change_id = ?1;

-- name: reshape_is_undo
SELECT new_value IS NULL FROM manual_change WHERE id = ?1 AND column IN ('mask', 'add');

-- name: reshape_restore
-- ?1: the snapshot. The changed faces go back to the objects that held them (no object's where
-- that object is gone: a rerun replaced it), the objects' 'project' instances and measures are
-- as they were (then restore_snapshot_rows, edits/merge.h: the instances); an added object
-- (?2) goes.
DELETE FROM pano_instance WHERE stage = 'project' AND object_id IN
  (SELECT value ->> 'id' FROM json_each(?1, '$.objects'));
DELETE FROM pano_instance WHERE object_id = ?2;
UPDATE face_segment SET object_id =
  (SELECT CASE WHEN EXISTS (SELECT 1 FROM object o WHERE o.id = value ->> 1) THEN value ->> 1 END
   FROM json_each(?1, '$.faces') WHERE value ->> 0 = face_segment.face_id)
WHERE face_id IN (SELECT value ->> 0 FROM json_each(?1, '$.faces'));
UPDATE object SET
  location_x = (SELECT value ->> 'location_x' FROM json_each(?1, '$.objects') WHERE value ->> 'id' = object.id),
  location_y = (SELECT value ->> 'location_y' FROM json_each(?1, '$.objects') WHERE value ->> 'id' = object.id),
  location_z = (SELECT value ->> 'location_z' FROM json_each(?1, '$.objects') WHERE value ->> 'id' = object.id),
  size_x = (SELECT value ->> 'size_x' FROM json_each(?1, '$.objects') WHERE value ->> 'id' = object.id),
  size_y = (SELECT value ->> 'size_y' FROM json_each(?1, '$.objects') WHERE value ->> 'id' = object.id),
  size_z = (SELECT value ->> 'size_z' FROM json_each(?1, '$.objects') WHERE value ->> 'id' = object.id),
  surface_area = (SELECT value ->> 'surface_area' FROM json_each(?1, '$.objects') WHERE value ->> 'id' = object.id),
  room_id = (SELECT value ->> 'room_id' FROM json_each(?1, '$.objects') WHERE value ->> 'id' = object.id),
  views = (SELECT value ->> 'views' FROM json_each(?1, '$.objects') WHERE value ->> 'id' = object.id)
WHERE id IN (SELECT value ->> 'id' FROM json_each(?1, '$.objects'));
DELETE FROM voxel WHERE node_type = 'object' AND node_id = ?2;
DELETE FROM attribute WHERE node_type = 'object' AND node_id = ?2;
DELETE FROM object WHERE id = ?2;

-- name: reshape_delete_reshape
DELETE FROM object_reshape WHERE change_id = ?1;

-- name: reshape_records
-- The reshapes in force, oldest first, with who made them.
SELECT r.change_id, coalesce(m.changed_by, ''), r.added, r.snapshot, r.object_id
FROM object_reshape r JOIN manual_change m ON m.id = r.change_id ORDER BY r.change_id;

-- name: reshape_manual_faces
-- The faces of the objects people added, which a rerun of the project stage keeps theirs.
SELECT f.face_id, f.object_id FROM face_segment f JOIN object o ON o.id = f.object_id
WHERE o.source = 'manual' ORDER BY f.face_id;

-- name: reshape_object_exists
SELECT 1 FROM object WHERE id = ?1;

-- name: reshape_delete_emptied
-- An automatic object a rerun made only of faces people's added objects hold.
DELETE FROM pano_instance WHERE object_id = ?1;
DELETE FROM object WHERE id = ?1;

-- name: reshape_face_objects
SELECT face_id, object_id FROM face_segment WHERE object_id IS NOT NULL;

-- name: reshape_rebase_added
-- After a rerun, the change ?1 that added an object: the objects its faces came from are gone, so its
-- undo frees the faces (no object's) and restores no other object.
UPDATE object_reshape SET objects = json_array(object_id),
  snapshot = json_set(snapshot,
    '$.faces', (SELECT json_group_array(json_array(value ->> 0, NULL))
                FROM json_each(snapshot, '$.faces')),
    '$.instances', json('[]'), '$.objects', json('[]'))
WHERE change_id = ?1 AND added = 1;
