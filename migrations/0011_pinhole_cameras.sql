-- Migration 11: posed pinhole images as first-class cameras (docs/CONVENTIONS.md). A pinhole
-- camera keeps OpenCV's lens distortion (k1 k2 p1 p2 k3; NULL: none) next to its intrinsics,
-- and the frame stage frames it by its own image, whole or in tiles: a frame of a pinhole
-- camera is the sub-image [tile_x, tile_x + tile_width) × [tile_y, tile_y + tile_height) of
-- the camera's image, in its pixels (NULL for the frames sampled from a panorama).
ALTER TABLE camera ADD COLUMN k1 REAL;
ALTER TABLE camera ADD COLUMN k2 REAL;
ALTER TABLE camera ADD COLUMN p1 REAL;
ALTER TABLE camera ADD COLUMN p2 REAL;
ALTER TABLE camera ADD COLUMN k3 REAL;
ALTER TABLE frame ADD COLUMN tile_x INTEGER;
ALTER TABLE frame ADD COLUMN tile_y INTEGER;
ALTER TABLE frame ADD COLUMN tile_width INTEGER;
ALTER TABLE frame ADD COLUMN tile_height INTEGER;
