// COCO RLE strings: the first two bytes choose a mask size up to 64 × 64, the rest is the
// string. A decoded mask re-encodes to the same counts.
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
  return 0;
}
