-- Migration 14: a posed RGB-D frame's depth image, where its reader found one (docs/CHECK.md,
-- "Depth"): a native scan's "depth" field or the <image>.depth.png beside it, ScanNet's
-- depth/<i>.png, nerfstudio's frames[].depth_file_path. 16-bit PNG, millimetres along the
-- camera's z, 0 where the sensor has none. NULL: none found, or ingested before schema 14
-- (sg3d check then looks beside the image, as it did before).
ALTER TABLE camera ADD COLUMN depth_path TEXT;
