// COCO run-length encoded masks, bit-compatible with pycocotools.
//
// A mask of height × width pixels is scanned column-major (x outer, y inner); counts alternate
// runs of 0 and 1, starting with a (possibly empty) run of 0. The compressed string form is the
// one pycocotools' rleToString writes (6-bit LEB128-like groups offset by 48, with the
// difference-from-two-back trick), so COCO tools read our masks unchanged.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace sg3d {

struct Rle {
  int height = 0;
  int width = 0;
  std::vector<uint32_t> counts;

  uint64_t Area() const;  // number of 1 pixels
  // Tight bounding box of the 1 pixels as x, y, w, h; all 0 if empty.
  void BoundingBox(int* x, int* y, int* w, int* h) const;
};

// `mask` is row-major, height × width, non-zero = inside.
Rle EncodeMask(const uint8_t* mask, int height, int width);
// The same for a mask that is zero outside a rectangle: `roi` is row-major roi_w × roi_h and
// sits at (roi_x, roi_y) of a height × width mask. Costs O(roi area + width), not O(h × w).
Rle EncodeMaskRoi(const uint8_t* roi, int roi_x, int roi_y, int roi_w, int roi_h, int height,
                  int width);
// Row-major 0/1 mask.
std::vector<uint8_t> DecodeMask(const Rle& rle);
// Sets the 1 pixels of `rle` to `label` in `image`, row-major rle.height × rle.width (a label
// image of the mask's size). Throws sg3d::Error if the counts run past the image.
void PaintMask(const Rle& rle, uint32_t label, uint32_t* image);

// One RLE per non-zero label of a row-major label image, in a single pass.
std::map<uint32_t, Rle> EncodeLabels(const uint32_t* labels, int height, int width);

// A row-major 0/1 mask of height × width from run lengths over its pixels in row-major order,
// starting with 0s (what sg3d serve's mask editor sends). Throws sg3d::Error naming `what`
// for a negative run, or runs that do not add up to height × width.
std::vector<uint8_t> MaskFromRuns(const std::vector<int64_t>& runs, int height, int width,
                                  const std::string& what);

std::string RleToString(const Rle& rle);
// Throws sg3d::Error if the string is malformed or its counts do not sum to height × width.
Rle RleFromString(const std::string& s, int height, int width);

}  // namespace sg3d
