-- Migration 8: merges and splits people made (sg3d serve --edit, sg3d merge, sg3d split;
-- docs/SERVE.md). A merge moves
-- one object's (one room's) faces, instances and children into another and deletes it. Its
-- history is a manual_change row (column 'merge', new_value: the merged id); these tables hold
-- the merges in force, with what undoing one needs and what a rerun needs to make it again.
-- A row outlives its kept node while a rerun replaces the objects (rooms): the project (rooms)
-- stage then carries the merge over to the new nodes that are the same things, with a new
-- manual_change row, or drops it.
--
-- snapshot: JSON object. merged: the merged node's row; kept: the kept node's columns the merge
-- changed; merged_faces, kept_faces: both face sets before the merge (face ids); and what moved
-- (instances, attributes, children), restored by an undo.
CREATE TABLE object_merge (
  change_id INTEGER PRIMARY KEY REFERENCES manual_change(id),
  object_id INTEGER NOT NULL,  -- kept (gone while a rerun replaces the objects)
  merged_id INTEGER NOT NULL,                                          -- deleted
  snapshot  TEXT NOT NULL
);
CREATE INDEX object_merge_object ON object_merge(object_id);

CREATE TABLE room_merge (
  change_id INTEGER PRIMARY KEY REFERENCES manual_change(id),
  room_id   INTEGER NOT NULL,    -- kept (gone while a rerun replaces the rooms)
  merged_id INTEGER NOT NULL,                                      -- deleted
  snapshot  TEXT NOT NULL
);
CREATE INDEX room_merge_room ON room_merge(room_id);

-- A split in force: faces of object_id went to the new object new_id. snapshot: JSON object with
-- both face sets (faces: the object's before, split_faces), the object's instances and measures
-- from before, and new_id's class.
CREATE TABLE object_split (
  change_id INTEGER PRIMARY KEY REFERENCES manual_change(id),
  object_id INTEGER NOT NULL,  -- split (gone while a rerun replaces the objects)
  new_id    INTEGER NOT NULL,  -- made of the split faces
  snapshot  TEXT NOT NULL
);
CREATE INDEX object_split_object ON object_split(object_id);

-- What people set on automatic objects and rooms, kept while a rerun replaces them. The clear
-- statements of the project and rooms stages fill it from the nodes they delete, whichever
-- stage's rerun clears them; the stage that makes the new nodes gives each entry to the new node
-- that is the same thing (more than half of each other's faces) and deletes the entries. Until
-- that stage runs again they wait. Re-ingesting a scan drops them, and the merges and splits.
CREATE TABLE carried_edit (
  id             INTEGER PRIMARY KEY,
  node_type      TEXT NOT NULL CHECK (node_type IN ('object', 'room')),
  old_id         INTEGER NOT NULL,  -- the deleted node's id, which its manual_change rows name
  faces          TEXT NOT NULL,     -- JSON array of its face ids
  class          TEXT,              -- objects: the class, when a person set it
  review         TEXT,              -- objects: the verdict, and when it was given
  verified_at    TEXT,
  scene_category TEXT,              -- rooms: the category, when a person set it
  name           TEXT,              -- rooms: the name, when a person set it
  changed_by     TEXT               -- who made the node's latest change
);
