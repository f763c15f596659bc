-- Statements of the db library.

-- name: insert_stage_run
INSERT INTO stage_run (stage, parameters, software_version, started_at, finished_at,
                       rows_written, message)
VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7);

-- name: count_user_tables
SELECT count(*) FROM sqlite_master WHERE type = 'table' AND name NOT LIKE 'sqlite_%';

-- name: insert_mesh
INSERT INTO mesh (building_id, vertex_count, face_count, vertices, faces, vertex_colors,
                  checksum, source_path)
VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8);

-- name: select_mesh
SELECT vertex_count, face_count, vertices, faces, vertex_colors, checksum FROM mesh
ORDER BY id LIMIT 1;

-- name: select_tables
SELECT name, type FROM sqlite_master WHERE type IN ('table', 'view') AND name NOT LIKE 'sqlite_%'
ORDER BY type, name;

-- name: select_stage_runs
SELECT id, stage, parameters, software_version, started_at, finished_at, rows_written, message
FROM stage_run ORDER BY id;

-- Stage outputs, cleared when the stage or one before it reruns (db/stage_run.h).

-- name: clear_project_outputs
DELETE FROM pano_instance WHERE stage = 'project';
UPDATE face_segment SET object_id = NULL
  WHERE object_id IN (SELECT id FROM object WHERE source = 'automatic');
DELETE FROM object WHERE source = 'automatic';

-- name: clear_aggregate_outputs
DELETE FROM pano_instance WHERE stage = 'aggregate';
UPDATE detection SET weight = NULL, final_class = NULL, pano_instance_id = NULL;

-- name: clear_detect_outputs
DELETE FROM detection;

-- name: clear_frame_outputs
DELETE FROM frame;
