-- Statements of the aggregate stage.



-- name: aggregate_detections
SELECT id, class, score, bbox_x, bbox_y, bbox_w, bbox_h, mask_rle FROM detection
WHERE frame_id = ?1 ORDER BY id;

-- name: insert_aggregate_instance
INSERT INTO pano_instance (camera_id, stage, class, score, area, bbox_x, bbox_y, bbox_w, bbox_h,
                           mask_rle)
VALUES (?1, 'aggregate', ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9);

-- name: update_detection_outcome
UPDATE detection SET weight = ?2, final_class = ?3, pano_instance_id = ?4 WHERE id = ?1;

-- name: clear_aggregate_outputs
-- What this stage wrote, deleted when it or an earlier stage reruns (the pipeline's
-- stage registry hands it to db::StageScope, which marks the stage as writing: the
-- manual-change triggers ignore these updates).
DELETE FROM pano_instance WHERE stage = 'aggregate';
UPDATE detection SET weight = NULL, final_class = NULL, pano_instance_id = NULL;
