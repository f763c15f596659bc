-- Statements of edits/carry.cc: what people set on earlier nodes, written on the new nodes of a
-- rerun that are the same things.

-- name: carry_review
-- An object's verdict (object.review, verified_at).
UPDATE object SET review = ?2, verified_at = ?3 WHERE id = ?1;

-- name: carry_record_class
-- A hand-set class carried to a new object is recorded on it (so that the next rerun carries it
-- again): ?2 the class the stage gave, ?3 the person's.
INSERT INTO manual_change (table_name, row_id, column, old_value, new_value, changed_by)
VALUES ('object', ?1, 'class', ?2, ?3, ?4);

-- name: carry_class
-- A class a person set, carried to a split-off piece made again, and to its instances.
UPDATE object SET class = ?2 WHERE id = ?1;
UPDATE pano_instance SET class = ?2 WHERE object_id = ?1 AND stage = 'project';

-- name: carry_record_name
-- A hand-set name carried to a new room is recorded on it (so that the next rerun carries it
-- again): ?2 the name the stage would give, ?3 the person's.
INSERT INTO manual_change (table_name, row_id, column, old_value, new_value, changed_by)
VALUES ('room', ?1, 'name', ?2, ?3, ?4);
