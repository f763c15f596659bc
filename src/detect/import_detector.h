// The `import` detector: detections made elsewhere (Detectron2, MMDetection, ... on the frames
// that `sg3d frames export` wrote), read from a COCO results JSON file:
//
//   [{"image_id": 17 | "file_name": "pano_000_y0_p0_f90.jpg",
//     "category_id": 62 | "category_name": "chair",
//     "score": 0.93, "bbox": [x, y, w, h],
//     "segmentation": {"size": [h, w], "counts": "RLE string" | [run, lengths]}
//                     | [[x0, y0, x1, y1, ...], ...]}]
//
// image_id is the frame's id (index.json of the export), file_name its exported file name;
// segmentation may be left out (box only). The whole file is checked when the detector is
// made: an unknown frame, class or a malformed mask is refused naming the entry and the field.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>

#include "detect/detector.h"

namespace sg3d {

struct ImportFrame {
  std::string name;  // frame.name; its exported file is name + ".jpg"
  int width = 0, height = 0;  // pixels
};

// frames: frame id → frame; classes: COCO category id → class name.
std::unique_ptr<Detector> MakeImportDetector(const std::string& path,
                                             const std::map<int64_t, ImportFrame>& frames,
                                             const std::map<int, std::string>& classes);

}  // namespace sg3d
