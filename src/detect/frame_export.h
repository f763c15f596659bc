// sg3d frames export: writes the frames of every panorama as JPEG files plus index.json (COCO
// "images" and "categories"), for detectors that run elsewhere; their COCO results come back
// through the import detector.
#pragma once

#include <string>

#include "db/database.h"

namespace sg3d {

struct FrameExportOptions {
  int jpeg_quality = 95;
};

// Returns the number of frames written. Frames come from the `frame` table (run the frame
// stage first).
size_t ExportFrames(db::Database& db, const std::string& out_dir,
                    const FrameExportOptions& options);

}  // namespace sg3d
