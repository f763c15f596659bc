// Camera JSON text → CameraFromJson: refused with an Error, or a camera within the limits.
#include "query/camera_spec.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  sg3d::fuzz::Expect([&] {
    const sg3d::query::CameraSpec c = sg3d::query::CameraFromJson(text);
    if (c.width <= 0 || c.height <= 0 || c.width > sg3d::query::kMaxSide) std::abort();
  });
  return 0;
}
