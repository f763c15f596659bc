-- Migration 13: a person's own mask for an object, or an object the pipeline missed
-- (docs/SERVE.md, "Drawing masks and adding objects"). A mask drawn on a view is cast onto the
-- mesh: the faces it covers become the object's, those of its own the view shows and the mask
-- leaves out become no object's. An added object (source 'manual') is made of the faces a mask
-- drawn with a class covers. Each is one manual_change row (column 'mask' or 'add') and one row
-- here holding what undoing it needs; a rerun of the project stage makes it again.
CREATE TABLE object_reshape (
  change_id INTEGER PRIMARY KEY REFERENCES manual_change(id),
  object_id INTEGER NOT NULL,  -- reshaped, or added
  added     INTEGER NOT NULL CHECK (added IN (0, 1)),  -- 1: the change made the object
  objects   TEXT NOT NULL,     -- JSON array of every object whose faces changed, it first
  snapshot  TEXT NOT NULL      -- the faces' objects, the objects' instances and measures from
                               -- before; the faces added and removed; the class
);
CREATE INDEX object_reshape_object ON object_reshape(object_id);
