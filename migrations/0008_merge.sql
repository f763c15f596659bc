-- Migration 8: merges people made (sg3d serve --edit, sg3d merge; docs/SERVE.md). A merge moves
-- one object's (one room's) faces, instances and children into another and deletes it. Its
-- history is a manual_change row (column 'merge', new_value: the merged id); these tables hold
-- the merges in force, with what undoing one needs and what a rerun needs to make it again.
-- A row goes with the kept node (ON DELETE CASCADE): when a rerun of the project (rooms) stage
-- replaces the objects (rooms), it carries the merge over to the new ones that are the same
-- things, with a new manual_change row, or drops it.
--
-- snapshot: JSON object. merged: the merged node's row; kept: the kept node's columns the merge
-- changed; merged_faces, kept_faces: both face sets before the merge (face ids); and what moved
-- (instances, attributes, children), restored by an undo.
CREATE TABLE object_merge (
  change_id INTEGER PRIMARY KEY REFERENCES manual_change(id),
  object_id INTEGER NOT NULL REFERENCES object(id) ON DELETE CASCADE,  -- kept
  merged_id INTEGER NOT NULL,                                          -- deleted
  snapshot  TEXT NOT NULL
);
CREATE INDEX object_merge_object ON object_merge(object_id);

CREATE TABLE room_merge (
  change_id INTEGER PRIMARY KEY REFERENCES manual_change(id),
  room_id   INTEGER NOT NULL REFERENCES room(id) ON DELETE CASCADE,  -- kept
  merged_id INTEGER NOT NULL,                                      -- deleted
  snapshot  TEXT NOT NULL
);
CREATE INDEX room_merge_room ON room_merge(room_id);
