-- Migration 7: people's verdicts on objects (sg3d serve, docs/SERVE.md). review is 'accepted'
-- or 'rejected' once a person has looked at the object (NULL: not yet); verified_at is when.
-- Set through `sg3d set DB object ID review accepted|rejected|unreviewed` or the page; the
-- trigger records each verdict in manual_change like the other settable columns.
ALTER TABLE object ADD COLUMN review TEXT CHECK (review IN ('accepted', 'rejected'));
ALTER TABLE object ADD COLUMN verified_at TEXT;

CREATE TRIGGER object_review_manual AFTER UPDATE OF review ON object
WHEN OLD.review IS NOT NEW.review AND NOT EXISTS (SELECT 1 FROM stage_writing)
BEGIN
  UPDATE object SET verified_at = CASE WHEN NEW.review IS NULL THEN NULL
                                       ELSE strftime('%Y-%m-%dT%H:%M:%SZ', 'now') END
   WHERE id = NEW.id;
  INSERT INTO manual_change (table_name, row_id, column, old_value, new_value)
  VALUES ('object', NEW.id, 'review', OLD.review, NEW.review);
END;
