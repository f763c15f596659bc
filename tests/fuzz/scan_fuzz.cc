// scan.json bytes in a scan folder with one real mesh and image → ReadScan.
#include <filesystem>

#include "scan/mesh_io.h"
#include "scan/scan.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string dir = [] {
    const std::string json = sg3d::fuzz::Scratch("scan.json", nullptr, 0);
    const std::string d = std::filesystem::path(json).parent_path().string();
    sg3d::Mesh m;
    m.vertices = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    m.faces = {0, 1, 2};
    sg3d::WritePly(m, d + "/mesh.ply");
    return d;
  }();
  sg3d::fuzz::Scratch("scan.json", data, size);
  sg3d::fuzz::Expect([&] { sg3d::ReadScan(dir); });
  return 0;
}
