// A synthetic building written in a dataset's own layout (`sg3d synth --layout`,
// docs/DATASETS.md), so that each reader round-trips on a building whose truth is known: the
// layout writers of the dataset format table (formats.h).
#pragma once

#include <string>

#include "datasets/formats.h"

namespace sg3d {

// Each writes the synthetic scan of `scan_dir` (as Synthesize wrote it: scan.json, mesh,
// panoramas, gt.db) under `out_dir` in its dataset's layout: its mesh, its panoramas
// (re-encoded losslessly as PNG where the dataset uses PNG), its registered poses and the
// ground truth as the dataset's annotations. Files follow the datasets' own field for field.
LayoutResult WriteGibsonLayout(const std::string& scan_dir, const std::string& out_dir);
LayoutResult Write2d3dsLayout(const std::string& scan_dir, const std::string& out_dir);
LayoutResult WriteMatterportLayout(const std::string& scan_dir, const std::string& out_dir);
LayoutResult WriteZindLayout(const std::string& scan_dir, const std::string& out_dir);
// The scan's posed pinhole images (synth --walk) as a nerfstudio capture: OUT/<name>/
// transforms.json, images/, mesh.ply (the scan's, byte for byte). No annotations.
LayoutResult WriteNerfstudioLayout(const std::string& scan_dir, const std::string& out_dir);
// The same as a COLMAP dense workspace: OUT/workspace/sparse/ with the model both in binary
// (cameras.bin, images.bin, points3D.bin: COLMAP's default) and as text, images/, and
// meshed-poisson.ply (the scan's mesh, byte for byte).
LayoutResult WriteColmapLayout(const std::string& scan_dir, const std::string& out_dir);
// The same as a ScanNet scan, both as ScanNet distributes it and with its SensReader export:
// OUT/scene0000_00/ with scene0000_00_vh_clean_2.ply (the scan's mesh, byte for byte),
// scene0000_00.sens (colour, depth, float poses and K), and color/<i>.jpg, depth/<i>.png,
// pose/<i>.txt and intrinsic/. The walk's lens must be undistorted (ScanNet's frames are).
LayoutResult WriteScannetLayout(const std::string& scan_dir, const std::string& out_dir);

}  // namespace sg3d
