// A room-label file for a 64-face mesh → ReadRoomLabels.
#include "scan/room_labels.h"
#include "tests/fuzz/fuzz_support.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = sg3d::fuzz::Scratch("rooms.txt", data, size);
  sg3d::fuzz::Expect([&] { sg3d::ReadRoomLabels(path, 64); });
  return 0;
}
