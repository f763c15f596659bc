// Reading and writing colour images (BGR Image8) by file name; JPEG and PNG, by extension.
#pragma once

#include <string>

#include "util/image.h"

namespace sg3d {

// Throws sg3d::Error naming the file if it cannot be read as an image.
void ReadColorImage(const std::string& path, Image8* out);
void WriteColorImage(const Image8& image, const std::string& path, int jpeg_quality = 95);

}  // namespace sg3d
