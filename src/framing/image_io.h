// Reading and writing colour images (BGR Image8) by file name; JPEG and PNG, by extension.
#pragma once

#include <string>

#include "db/readers.h"
#include "util/image.h"

namespace sg3d {

// Throws sg3d::Error naming the file if it cannot be read as an image.
void ReadColorImage(const std::string& path, Image8* out);
void WriteColorImage(const Image8& image, const std::string& path, int jpeg_quality = 95);
// The JPEG file's bytes, in memory.
std::string EncodeJpeg(const Image8& image, int jpeg_quality = 90);

// A panorama's image: checked against the checksum ingest recorded (a file replaced or cut
// since ingest is refused, naming it) and against the stored size.
void ReadPanoramaImage(const db::PanoramaRow& panorama, Image8* out);

}  // namespace sg3d
