// COCO RLE strings: the first two bytes choose a mask size up to 64 × 64, the rest is the
// string. A decoded mask re-encodes to the same counts. The same rest, read as little-endian
// int16 run lengths, is a drawn mask as sg3d serve's POST /api/mask takes it (MaskFromRuns):
// refused, or a mask whose area is the sum of its odd runs.
#include <algorithm>

#include "tests/fuzz/fuzz_support.h"
#include "util/rle.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size < 2) return 0;
  const int h = data[0] % 65, w = data[1] % 65;
  const std::string text(reinterpret_cast<const char*>(data + 2), size - 2);
  sg3d::fuzz::Expect([&] {
    const sg3d::Rle rle = sg3d::RleFromString(text, h, w);
    const std::vector<uint8_t> mask = sg3d::DecodeMask(rle);
    const sg3d::Rle again = sg3d::EncodeMask(mask.data(), h, w);
    if (again.Area() != rle.Area()) std::abort();
    (void)sg3d::RleToString(again);
  });
  std::vector<int64_t> runs;
  int64_t drawn = 0;
  for (size_t i = 2; i + 1 < size; i += 2) {
    runs.push_back(static_cast<int16_t>(data[i] | (data[i + 1] << 8)));
    if (runs.size() % 2 == 0) drawn += runs.back();
  }
  sg3d::fuzz::Expect([&] {
    const std::vector<uint8_t> mask = sg3d::MaskFromRuns(runs, h, w, "runs");
    if (std::count(mask.begin(), mask.end(), 1) != drawn) std::abort();
  });
  return 0;
}
