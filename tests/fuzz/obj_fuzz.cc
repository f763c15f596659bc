// OBJ text → ParseObj (line checks, tinyobjloader), then ValidateMesh.
#include "scan/mesh_io.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  sg3d::fuzz::Expect([&] { sg3d::ValidateMesh(sg3d::ParseObj(text, "fuzz.obj"), "fuzz.obj"); });
  return 0;
}
