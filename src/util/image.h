// Plain images shared between libraries, so that OpenCV types stay inside the .cc files that
// process pixels (they wrap these buffers without copying).
#pragma once

#include <cstdint>
#include <vector>

namespace sg3d {

// Row-major, interleaved channels.
template <typename T>
struct ImageOf {
  int width = 0;
  int height = 0;
  int channels = 1;
  std::vector<T> data;

  void Resize(int w, int h, int c) {
    width = w;
    height = h;
    channels = c;
    data.resize(static_cast<size_t>(w) * h * c);
  }
  T& at(int x, int y, int c = 0) {
    return data[(static_cast<size_t>(y) * width + x) * channels + c];
  }
  const T& at(int x, int y, int c = 0) const {
    return data[(static_cast<size_t>(y) * width + x) * channels + c];
  }
};

using Image8 = ImageOf<uint8_t>;       // colour images: 3 channels, BGR (OpenCV order)
using LabelImage = ImageOf<uint32_t>;  // one label per pixel, 0 = none

}  // namespace sg3d
