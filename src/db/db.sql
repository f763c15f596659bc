-- Statements of the db library.

-- name: insert_stage_run
INSERT INTO stage_run (stage, parameters, software_version, started_at, finished_at,
                       rows_written, message)
VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7);

-- name: count_user_tables
SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%';

-- name: count_sg3d_signature_tables
-- Tables every sg3d schema since version 1 has: a database of schema 1 or 2 that predates the
-- application id is recognised by them.
SELECT count(*) FROM sqlite_master WHERE type = 'table'
  AND name IN ('building', 'camera', 'mesh', 'stage_run');

-- name: insert_mesh
INSERT INTO mesh (building_id, vertex_count, face_count, vertices, faces, vertex_colors,
                  checksum, source_path)
VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8);

-- name: select_mesh
SELECT vertex_count, face_count, vertices, faces, vertex_colors, checksum FROM mesh
ORDER BY id LIMIT 1;

-- name: select_mesh_checksum
SELECT checksum FROM mesh ORDER BY id LIMIT 1;

-- name: select_tables
SELECT name, type FROM sqlite_master WHERE type IN ('table', 'view') AND name NOT LIKE 'sqlite_%'
ORDER BY type, name;

-- name: stage_is_current
-- A run of stage ?1 whose outputs no later run cleared.
SELECT 1 FROM stage_run WHERE stage = ?1 AND cleared_by IS NULL LIMIT 1;

-- name: current_stage_parameters
-- The options (JSON) of the latest run of stage ?1 whose outputs are still there.
SELECT parameters FROM stage_run WHERE stage = ?1 AND cleared_by IS NULL ORDER BY id DESC LIMIT 1;

-- name: mark_stage_runs_cleared
-- The earlier runs of a stage whose outputs the run ?1 cleared.
UPDATE stage_run SET cleared_by = ?1 WHERE stage = ?2 AND id < ?1 AND cleared_by IS NULL;

-- name: begin_stage_writing
INSERT INTO stage_writing (stage) VALUES (?1);

-- name: end_stage_writing
DELETE FROM stage_writing WHERE stage = ?1;

-- name: select_stage_runs
SELECT id, stage, parameters, software_version, started_at, finished_at, rows_written, message,
       cleared_by
FROM stage_run ORDER BY id;

-- name: select_stage_runs_v2
-- Schema 2 and 3 (read-only opens read them as they are): no cleared_by yet.
SELECT id, stage, parameters, software_version, started_at, finished_at, rows_written, message,
       NULL
FROM stage_run ORDER BY id;
