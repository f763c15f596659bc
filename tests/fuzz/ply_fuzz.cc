// PLY bytes → ParsePly, then ValidateMesh: refused with an Error or read.
#include "scan/mesh_io.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::vector<char> bytes(data, data + size);
  sg3d::fuzz::Expect([&] { sg3d::ValidateMesh(sg3d::ParsePly(bytes, "fuzz.ply"), "fuzz.ply"); });
  return 0;
}
