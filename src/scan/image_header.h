// Image size from the file header alone (PNG, JPEG), so ingest validates panoramas without
// decoding them.
#pragma once

#include <string>

namespace sg3d {

struct ImageHeader {
  std::string format;  // "png" or "jpeg"
  int width = 0;
  int height = 0;
};

// Throws sg3d::Error naming the file if it cannot be read or is neither PNG nor JPEG.
ImageHeader ReadImageHeader(const std::string& path);

}  // namespace sg3d
