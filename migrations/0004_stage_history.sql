-- Migration 4: the stage history says what the database holds now. A stage run that clears the
-- outputs of earlier runs (its own stage's and every later stage's) marks their stage_run rows
-- with its own id, so a rerun --from rooms that stops during attributes no longer leaves the
-- earlier attributes and relations runs looking current (db/stage_scope.h, sg3d info).
ALTER TABLE stage_run ADD COLUMN cleared_by INTEGER REFERENCES stage_run(id);
