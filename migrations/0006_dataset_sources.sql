-- Migration 6: buildings read from datasets' own layouts (docs/DATASETS.md). A building says
-- which reader made it, so that later stages (the simulated detector) read its source again the
-- same way; scan_checksum is then the checksum of the dataset's index file (Gibson's
-- camera_poses.csv, 2D-3D-S's semantic.obj, Matterport's .house, ZInD's zind_data.json).
ALTER TABLE building ADD COLUMN source_format TEXT NOT NULL DEFAULT 'native';
