#include "util/checksum.h"

#include <cstdio>
#include <fstream>
#include <vector>

#include "util/error.h"

namespace sg3d {

void Fnv1a64::Update(const void* data, size_t size) {
  const auto* p = static_cast<const unsigned char*>(data);
  uint64_t h = hash_;
  for (size_t i = 0; i < size; ++i) {
    h ^= p[i];
    h *= 0x100000001b3ull;
  }
  hash_ = h;
}

std::string Fnv1a64::HexDigest() const {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(hash_));
  return buf;
}

std::string FileChecksum(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(path, ": cannot open file for reading");
  Fnv1a64 h;
  std::vector<char> buf(1 << 16);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    h.Update(buf.data(), static_cast<size_t>(in.gcount()));
  }
  return h.HexDigest();
}

void VerifyFileChecksum(const std::string& path, const std::string& expected) {
  if (expected.empty()) return;
  const std::string got = FileChecksum(path);
  if (got != expected) {
    Fail(path, ": the file changed since ingest (checksum ", got, ", ingest recorded ", expected,
         "): ingest the scan again");
  }
}

}  // namespace sg3d
