// COCO results JSON for two 64-pixel frames → the import detector's reader.
#include "detect/import_detector.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::map<int64_t, sg3d::ImportFrame> frames = {{1, {"pano_000_f0", 64, 64}},
                                                              {2, {"pano_000_f1", 64, 64}}};
  static const std::map<int, std::string> classes = {{62, "chair"}, {72, "tv"}};
  const std::string path = sg3d::fuzz::Scratch("results.json", data, size);
  sg3d::fuzz::Expect([&] { sg3d::MakeImportDetector(path, frames, classes); });
  return 0;
}
