-- Statements of edits/edit.cc: people's changes to settable columns and user attributes
-- (sg3d set), the ids new nodes take, and the undo of a column change.

-- Columns people may set (sg3d set; edits/edit.h). The manual-change triggers record them.
-- name: set_building_name
UPDATE building SET name = ?2 WHERE id = ?1;

-- name: set_building_function
UPDATE building SET function = ?2 WHERE id = ?1;

-- name: set_room_name
UPDATE room SET name = ?2 WHERE id = ?1;

-- name: set_room_scene_category
UPDATE room SET scene_category = ?2 WHERE id = ?1;

-- name: set_object_class
UPDATE object SET class = ?2 WHERE id = ?1;

-- name: set_object_material
UPDATE object SET material = ?2 WHERE id = ?1;

-- name: set_object_visual_texture
UPDATE object SET visual_texture = ?2 WHERE id = ?1;

-- name: set_object_tactile_texture
UPDATE object SET tactile_texture = ?2 WHERE id = ?1;

-- name: set_object_review
-- 'unreviewed' takes the verdict back (NULL).
UPDATE object SET review = nullif(?2, 'unreviewed') WHERE id = ?1;

-- name: vocabulary_review
SELECT 'accepted' UNION ALL SELECT 'rejected' UNION ALL SELECT 'unreviewed';

-- name: select_manual_change
SELECT table_name, row_id, column, old_value FROM manual_change WHERE id = ?1;

-- name: later_manual_change
-- The latest change after ?4 of the same node's column: an undo of ?4 would silently drop it.
SELECT id, coalesce(changed_by, '') FROM manual_change
WHERE table_name = ?1 AND row_id = ?2 AND column = ?3 AND id > ?4
ORDER BY id DESC LIMIT 1;

-- name: first_unused_object_id
-- Above every object id in the table or named by people's changes, user attributes or merges.
SELECT 1 + max(coalesce((SELECT max(id) FROM object), 0),
  coalesce((SELECT max(row_id) FROM manual_change WHERE table_name = 'object'), 0),
  coalesce((SELECT max(node_id) FROM attribute WHERE node_type = 'object'), 0),
  coalesce((SELECT max(merged_id) FROM object_merge), 0),
  coalesce((SELECT max(new_id) FROM object_split), 0),
  coalesce((SELECT max(CAST(coalesce(new_value, old_value) AS INTEGER)) FROM manual_change
            WHERE table_name = 'object' AND column IN ('merge', 'split')), 0));

-- name: first_unused_room_id
SELECT 1 + max(coalesce((SELECT max(id) FROM room), 0),
  coalesce((SELECT max(row_id) FROM manual_change WHERE table_name = 'room'), 0),
  coalesce((SELECT max(node_id) FROM attribute WHERE node_type = 'room'), 0),
  coalesce((SELECT max(merged_id) FROM room_merge), 0),
  coalesce((SELECT max(CAST(coalesce(new_value, old_value) AS INTEGER)) FROM manual_change
            WHERE table_name = 'room' AND column = 'merge'), 0));

-- name: last_manual_change
SELECT coalesce(max(id), 0) FROM manual_change;

-- name: sign_manual_changes
UPDATE manual_change SET changed_by = ?1 WHERE id > ?2;

-- name: set_user_attribute
INSERT INTO attribute (node_type, node_id, key, value, source) VALUES (?1, ?2, ?3, ?4, ?5)
ON CONFLICT (node_type, node_id, key) DO UPDATE SET value = excluded.value,
  source = excluded.source, created_at = strftime('%Y-%m-%dT%H:%M:%SZ', 'now');

-- name: node_exists_building
SELECT 1 FROM building WHERE id = ?1;

-- name: node_exists_room
SELECT 1 FROM room WHERE id = ?1;

-- name: node_exists_object
SELECT 1 FROM object WHERE id = ?1;

-- name: node_exists_camera
SELECT 1 FROM camera WHERE id = ?1;

-- name: node_exists_floor
SELECT 1 FROM floor WHERE id = ?1;

-- name: vocabulary_scene_category
SELECT name FROM scene_category ORDER BY name;

-- name: vocabulary_class
SELECT name FROM class ORDER BY idx;

-- name: vocabulary_material
SELECT name FROM material ORDER BY name;

-- name: vocabulary_visual_texture
SELECT name FROM visual_texture ORDER BY name;

-- name: vocabulary_tactile_texture
SELECT name FROM tactile_texture ORDER BY name;
