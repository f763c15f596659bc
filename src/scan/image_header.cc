#include "scan/image_header.h"

#include <algorithm>
#include <cstring>
#include <fstream>
#include <vector>

#include "util/error.h"

namespace sg3d {
namespace {

uint32_t Be32(const unsigned char* p) {
  return uint32_t(p[0]) << 24 | uint32_t(p[1]) << 16 | uint32_t(p[2]) << 8 | p[3];
}
uint16_t Be16(const unsigned char* p) { return static_cast<uint16_t>(p[0] << 8 | p[1]); }

// The last bytes of the file (at most `n`).
std::vector<unsigned char> Tail(std::ifstream& in, size_t n) {
  in.clear();
  in.seekg(0, std::ios::end);
  const auto size = static_cast<size_t>(in.tellg());
  const size_t k = std::min(n, size);
  std::vector<unsigned char> out(k);
  in.seekg(static_cast<std::streamoff>(size - k));
  in.read(reinterpret_cast<char*>(out.data()), static_cast<std::streamsize>(k));
  return out;
}

bool JpegEnds(std::ifstream& in) {
  const std::vector<unsigned char> t = Tail(in, 66);
  for (size_t i = t.size(); i >= 2; --i) {
    if (t[i - 2] == 0xFF && t[i - 1] == 0xD9) return true;
  }
  return false;
}

bool PngEnds(std::ifstream& in) {
  static const unsigned char kIend[12] = {0, 0, 0, 0, 'I', 'E', 'N', 'D', 0xAE, 0x42, 0x60, 0x82};
  const std::vector<unsigned char> t = Tail(in, 12);
  return t.size() == 12 && std::memcmp(t.data(), kIend, 12) == 0;
}

}  // namespace

ImageHeader ReadImageHeader(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(path, ": cannot open image");
  unsigned char sig[24] = {};
  in.read(reinterpret_cast<char*>(sig), sizeof sig);
  const auto got = in.gcount();
  static const unsigned char kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
  if (got >= 24 && std::memcmp(sig, kPng, 8) == 0 && std::memcmp(sig + 12, "IHDR", 4) == 0) {
    return {"png", static_cast<int>(Be32(sig + 16)), static_cast<int>(Be32(sig + 20)), PngEnds(in)};
  }
  if (got >= 4 && sig[0] == 0xFF && sig[1] == 0xD8) {
    in.clear();
    in.seekg(2);
    for (;;) {
      int c = in.get();
      if (c == EOF) break;
      if (c != 0xFF) continue;
      int marker;
      do marker = in.get();
      while (marker == 0xFF);
      if (marker == EOF) break;
      if (marker == 0xD8 || marker == 0x01 || (marker >= 0xD0 && marker <= 0xD7)) continue;
      if (marker == 0xD9 || marker == 0xDA) break;  // end of image, start of scan
      unsigned char len_bytes[2];
      if (!in.read(reinterpret_cast<char*>(len_bytes), 2)) break;
      const int len = Be16(len_bytes);
      const bool sof =
          (marker >= 0xC0 && marker <= 0xCF) && marker != 0xC4 && marker != 0xC8 && marker != 0xCC;
      if (sof) {
        unsigned char b[5];
        if (!in.read(reinterpret_cast<char*>(b), 5)) break;
        return {"jpeg", Be16(b + 3), Be16(b + 1), JpegEnds(in)};
      }
      in.seekg(len - 2, std::ios::cur);
    }
    Fail(path, ": JPEG without a frame header (truncated or corrupt)");
  }
  Fail(path, ": not a PNG or JPEG image");
}

}  // namespace sg3d
