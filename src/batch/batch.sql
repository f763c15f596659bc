-- Statements of sg3d batch (docs/BATCH.md).

-- name: batch_stages_done
-- The stages whose rows stand: a run not cleared by a later one.
SELECT DISTINCT stage FROM stage_run WHERE cleared_by IS NULL;
