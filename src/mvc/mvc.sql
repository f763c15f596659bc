-- Statements of the project (multi-view consistency) stage.

-- name: instance_frames
-- The frames whose detections made each aggregate instance of a panorama: its evidence.
SELECT d.pano_instance_id, count(DISTINCT d.frame_id)
FROM detection d JOIN pano_instance i ON i.id = d.pano_instance_id
WHERE i.camera_id = ?1 AND i.stage = 'aggregate'
GROUP BY d.pano_instance_id;

-- name: camera_frame_count
-- Frames of a camera: a camera the frame stage left out (--image-stride) holds no evidence.
SELECT count(*) FROM frame WHERE camera_id = ?1;

-- name: insert_project_object
INSERT INTO object (building_id, class, score, source, location_x, location_y, location_z,
                    size_x, size_y, size_z, surface_area, views, id)
VALUES (?1, ?2, ?3, 'automatic', ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12);

-- name: insert_object_candidate
INSERT INTO object_candidate (building_id, class, score, views, face_count, surface_area,
                              location_x, location_y, location_z, size_x, size_y, size_z, reason)
VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13);

-- name: insert_refined_pose
INSERT INTO camera_pose_refined (camera_id, px, py, pz, qw, qx, qy, qz, rotation_deg,
                                 translation_m, agreement_before, agreement_after, samples)
VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10, ?11, ?12, ?13);

-- name: upsert_face_objects
-- Multi-row (db/bulk_insert.h): the value groups go between this and upsert_face_objects_tail.
INSERT INTO face_segment (face_id, object_id) VALUES

-- name: upsert_face_objects_tail
ON CONFLICT (face_id) DO UPDATE SET object_id = excluded.object_id

-- name: insert_project_instance
INSERT INTO pano_instance (camera_id, stage, class, score, area, bbox_x, bbox_y, bbox_w, bbox_h,
                           mask_rle, object_id)
VALUES (?1, 'project', ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10);

-- name: project_instance_count
SELECT count(*) FROM pano_instance WHERE stage = 'project';

-- name: clear_project_outputs
-- What this stage wrote, deleted when it or an earlier stage reruns (the pipeline's
-- stage registry hands it to db::StageScope, which marks the stage as writing: the
-- manual-change triggers ignore these updates).
-- People's verdicts and hand-set classes wait in carried_edit for the new objects.
INSERT INTO carried_edit (node_type, old_id, faces, class, review, verified_at, changed_by)
SELECT 'object', o.id,
       (SELECT json_group_array(f.face_id) FROM face_segment f WHERE f.object_id = o.id),
       CASE WHEN EXISTS (SELECT 1 FROM manual_change m WHERE m.table_name = 'object'
                         AND m.row_id = o.id AND m.column = 'class') THEN o.class END,
       o.review, o.verified_at,
       (SELECT m.changed_by FROM manual_change m WHERE m.table_name = 'object'
         AND m.row_id = o.id ORDER BY m.id DESC LIMIT 1)
FROM object o
WHERE o.source = 'automatic' AND (o.review IS NOT NULL OR EXISTS
  (SELECT 1 FROM manual_change m WHERE m.table_name = 'object' AND m.row_id = o.id
   AND m.column = 'class'));
DELETE FROM pano_instance WHERE stage = 'project';
DELETE FROM object_candidate;
DELETE FROM camera_pose_refined;
UPDATE face_segment SET object_id = NULL
  WHERE object_id IN (SELECT id FROM object WHERE source = 'automatic');
DELETE FROM object WHERE source = 'automatic';
DELETE FROM face_structure WHERE source = 'automatic';
