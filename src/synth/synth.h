// sg3d synth: a synthetic building as a native scan plus its ground truth (docs/SYNTH.md, the
// test bed). Deterministic for a seed: the same options give the same files, byte for byte.
//
//   DIR/scan.json          native scan (docs/SCAN_FORMAT.md), poses with registration noise
//   DIR/mesh.ply           the scanned mesh: vertex noise, fragments, holes
//   DIR/pano/pano_NNN.jpg  equirectangular panoramas rendered from the true poses
//   DIR/frames/frame_NNNNN.jpg  with --walk N: posed pinhole frames of a walk (walk_width ×
//                          walk_height, walk_fov), rendered likewise
//   DIR/distractors.json   the mirror and the picture (sources of false detections)
//   DIR/gt.db              ground truth in the sg3d schema: rooms, objects, face_segment,
//                          cameras with true poses, pano_instance rows (stage ground_truth)
#pragma once

#include <cstdint>
#include <string>

namespace sg3d {

struct SynthOptions {
  uint64_t seed = 1;
  int floors = 1;                // storeys, 3 m apart
  int rooms = 6;                 // rooms per floor (fewer if the footprint cannot be split)
  int pano_width = 2048;         // panorama width; height is half
  int max_cameras_per_room = 3;  // 1 to this many, by room area
  double max_edge = 0.2;         // m, longest triangle edge of furniture and background
  // Realism knobs (docs/SYNTH.md). Defaults give a plausible, moderately hard scan.
  double pose_noise_m = 0.02;     // σ of the registration error in position, m
  double pose_noise_deg = 0.5;    // σ of the registration error in rotation, degrees
  double vertex_noise_m = 0.004;  // σ of the mesh vertex noise, m
  double fragmentation = 0.03;    // probability that a surface patch is detached
  double hole_fraction = 0.01;    // fraction of faces removed, in clusters
  // The scanned mesh: "model", the building's own triangles with holes, fragments and vertex
  // noise; or "depth", scanner-like (docs/SYNTH.md): rebuilt from each panorama's depth image
  // of scan_width × scan_width / 2, vertices on the pixel rays with range noise of
  // vertex_noise_m, holes of hole_fraction in clusters, the panoramas' surfaces overlapping
  // where they meet, as a depth camera's or scanner's mesh is.
  std::string mesh = "model";
  int scan_width = 512;
  bool mirror = true;             // a mirror in the bathroom (reflections)
  bool picture = true;            // a framed picture of a potted plant in the living room
  int jpeg_quality = 92;
  // A walk of posed pinhole frames, as an RGB-D or phone capture is (docs/SYNTH.md): at every
  // standing spot (the panoramas' positions), a person turning on the spot's 0.3 m circle,
  // the camera tilted 10° to 30° down; the frames shared evenly among the spots, each frame's
  // registration noise as a panorama's. 0: none.
  int walk_frames = 0;
  int walk_width = 640, walk_height = 480;
  double walk_fov = 70;             // horizontal, degrees
  double walk_k1 = 0, walk_k2 = 0;  // the walk lens's radial distortion (OpenCV's k1, k2)
  bool panoramas = true;            // false: the walk's frames are the scan's only cameras

  void Check() const;
  std::string ToJson() const;
  static SynthOptions FromJson(const std::string& text);  // ToJson's text back
};

struct SynthResult {
  size_t floors = 0, rooms = 0, objects = 0, panoramas = 0, images = 0, faces = 0;
  std::string gt_db;
};

// Writes the scan and gt.db into out_dir (created if needed; existing outputs replaced).
SynthResult Synthesize(const std::string& out_dir, const SynthOptions& options);

}  // namespace sg3d
