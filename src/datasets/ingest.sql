-- Statements of the ingest stage.

-- name: clear_ingest_outputs
-- Re-ingesting replaces everything: the cascade removes cameras, mesh, rooms, objects, frames,
-- detections, instances and pairs; face_segment is keyed by face and cleared by hand.
DELETE FROM face_segment;
DELETE FROM building;

-- name: ingest_drop_edits
-- People's edits waiting for the new objects and rooms (carried_edit) and their merges,
-- splits, drawn masks and added objects name faces of the old mesh: dropped when the new mesh
-- differs.
DELETE FROM carried_edit;
DELETE FROM object_merge;
DELETE FROM object_split;
DELETE FROM object_reshape;
DELETE FROM room_merge;

-- name: ingest_has_mesh
SELECT 1 FROM mesh LIMIT 1;

-- name: insert_building
INSERT INTO building (name, source_path, source_format, scan_checksum,
                      center_x, center_y, center_z, size_x, size_y, size_z)
VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10);

-- name: insert_camera
INSERT INTO camera (building_id, name, modality, projection, width, height, fx, fy, cx, cy,
                    fov_h, fov_v, px, py, pz, qw, qx, qy, qz, image_path, image_checksum,
                    k1, k2, p1, p2, k3, depth_path)
VALUES (?1, ?2, 'rgb', ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13, ?14, ?15, ?16, ?17, ?18,
        ?19, ?20, ?21, ?22, ?23, ?24, ?25, ?26);

-- name: ingest_room
-- ?3: the scene category the label file gives (NULL: none; the rooms stage infers one).
INSERT INTO room (building_id, name, source, scene_category, scene_category_source)
VALUES (?1, ?2, 'scan', ?3, CASE WHEN ?3 IS NULL THEN NULL ELSE 'scan' END);

-- name: ingest_scene_category
SELECT 1 FROM scene_category WHERE name = ?1;

-- name: ingest_face_room
INSERT INTO face_segment (face_id, room_id) VALUES (?1, ?2);
