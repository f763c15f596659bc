#include "datasets/formats.h"

#include "datasets/datasets.h"
#include "datasets/layouts.h"
#include "util/error.h"

namespace sg3d {

namespace fs = std::filesystem;

namespace {

Scan ReadNative(const std::string& src, const SourceOptions& options) {
  return ReadScan(src, {options.quaternion_tolerance});
}

}  // namespace

const DatasetFormats& DefaultDatasetFormats() {
  static const DatasetFormats formats = {
      {"native", "sg3d's own scan folder: scan.json, a mesh, panoramas (docs/SCAN_FORMAT.md)",
       &ReadNative, [](const fs::path& dir) { return dir / "scan.json"; }, nullptr},
      {"gibson", "Gibson: mesh.obj, pano/rgb, camera poses, the 3D Scene Graph .npz", &ReadGibson,
       [](const fs::path& dir) { return dir / "mesh.obj"; }, &WriteGibsonLayout},
      {"2d3ds", "Stanford 2D-3D-S: an area's 3d/semantic.obj, pano/rgb and pano/pose", &Read2d3ds,
       [](const fs::path& dir) { return dir / "3d" / "semantic.obj"; }, &Write2d3dsLayout},
      {"matterport", "Matterport3D: a house's mesh, skyboxes (stitched), .house regions",
       &ReadMatterport,
       [](const fs::path& dir) {
         return dir / "house_segmentations" / (dir.filename().string() + ".house");
       },
       &WriteMatterportLayout},
      {"zind", "Zillow Indoor: zind_data.json room layouts (a mesh built from them), panos",
       &ReadZind, [](const fs::path& dir) { return dir / "zind_data.json"; }, &WriteZindLayout},
      {"nerfstudio",
       "nerfstudio / phone captures: transforms.json (posed pinhole frames) and a mesh beside it",
       &ReadNerfstudio, [](const fs::path& dir) { return dir / "transforms.json"; },
       &WriteNerfstudioLayout},
      {"colmap",
       "COLMAP: a dense workspace's sparse/ model (.bin or .txt), images/, meshed-poisson.ply",
       &ReadColmap,
       [](const fs::path& dir) {
         return fs::exists(dir / "sparse" / "0") ? dir / "sparse" / "0" / "images.bin"
                                                 : dir / "sparse" / "images.bin";
       },
       &WriteColmapLayout},
      {"scannet",
       "ScanNet: a scan's <scene>_vh_clean_2.ply and its SensReader export (color/, pose/, "
       "intrinsic/)",
       &ReadScannet,
       [](const fs::path& dir) { return dir / (dir.filename().string() + "_vh_clean_2.ply"); },
       &WriteScannetLayout},
  };
  return formats;
}

std::string DatasetFormatNames(const DatasetFormats& formats, bool with_layout) {
  std::string names;
  for (const DatasetFormat& f : formats) {
    if (!with_layout || f.write_layout) names += (names.empty() ? "" : ", ") + f.name;
  }
  return names;
}

const DatasetFormat& FindDatasetFormat(const DatasetFormats& formats, const std::string& name,
                                       const std::string& option) {
  for (const DatasetFormat& f : formats) {
    if (f.name == name) return f;
  }
  Fail(option, ": unknown dataset format '", name, "' (formats: ", DatasetFormatNames(formats),
       ")");
}

}  // namespace sg3d
