// Image size from the file header alone (PNG, JPEG), so ingest validates panoramas without
// decoding them.
#pragma once

#include <string>

namespace sg3d {

struct ImageHeader {
  std::string format;  // "png" or "jpeg"
  int width = 0;
  int height = 0;
  // The file ends as a whole image does (JPEG: the end-of-image marker, allowing up to 64
  // bytes of padding; PNG: the IEND chunk). A file cut short decodes with a grey remainder and
  // only a warning from libjpeg, so ingest checks this.
  bool complete = false;
};

// Throws sg3d::Error naming the file if it cannot be read or is neither PNG nor JPEG.
ImageHeader ReadImageHeader(const std::string& path);

}  // namespace sg3d
