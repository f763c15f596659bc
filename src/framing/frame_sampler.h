// Samples rectilinear frames from a panorama in memory (OpenCV remap; no file per frame).
//
// The panorama → frame maps depend only on (pitch, FoV, size) and the panorama's size; a yaw
// is a shift in longitude, i.e. of the map's x. Maps are computed once per (pitch, FoV, size)
// by Prepare and shifted per frame, so a 225-frame set costs 9 map computations.
#pragma once

#include <memory>
#include <vector>

#include "framing/frame_set.h"
#include "util/image.h"

namespace sg3d {

class FrameSampler {
 public:
  FrameSampler(int pano_width, int pano_height);
  ~FrameSampler();
  FrameSampler(const FrameSampler&) = delete;
  FrameSampler& operator=(const FrameSampler&) = delete;

  // Computes the maps the specs need. Must precede Sample* for those specs; after it, Sample*
  // may run concurrently.
  void Prepare(const std::vector<FrameSpec>& specs);

  // Binds a panorama, or a pinhole camera's image whose frames are tiles (BGR, pano_width ×
  // pano_height), for SampleColor; copied once, padded.
  void SetPanorama(const Image8& pano);
  // Binds a label image (instance ids, 0 = none) for SampleLabels.
  void SetLabels(const LabelImage& labels);

  // Bilinear colour frame, size × size × 3; a tile of a pinhole image is its pixels, copied.
  void SampleColor(const FrameSpec& spec, Image8* out) const;
  // Nearest-neighbour labels, size × size (a tile: its pixels).
  void SampleLabels(const FrameSpec& spec, LabelImage* out) const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// Continuous panorama pixel coordinates (pixel (u, v) covers [u, u+1)) of the frame pixel
// centre (x + ½, y + ½).
Eigen::Vector2d FramePixelToPanorama(const FrameSpec& spec, int pano_width, int pano_height,
                                     double x, double y);
// Continuous frame coordinates of a panorama-camera direction; false if behind the frame.
bool PanoramaDirectionToFrame(const FrameSpec& spec, const Eigen::Vector3d& d_camera,
                              Eigen::Vector2d* frame_xy);

}  // namespace sg3d
