-- Statements of the aggregate stage.


-- name: aggregate_panoramas
SELECT id, name, width, height FROM camera WHERE projection = 'equirectangular' ORDER BY id;


-- name: aggregate_detections
SELECT id, class, score, bbox_x, bbox_y, bbox_w, bbox_h, mask_rle FROM detection
WHERE frame_id = ?1 ORDER BY id;

-- name: insert_aggregate_instance
INSERT INTO pano_instance (camera_id, stage, class, score, area, bbox_x, bbox_y, bbox_w, bbox_h,
                           mask_rle)
VALUES (?1, 'aggregate', ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9);

-- name: update_detection_outcome
UPDATE detection SET weight = ?2, final_class = ?3, pano_instance_id = ?4 WHERE id = ?1;
