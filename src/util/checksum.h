// FNV-1a 64-bit checksums: detect changed files and blobs (not a cryptographic hash).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace sg3d {

class Fnv1a64 {
 public:
  void Update(const void* data, size_t size);
  uint64_t Digest() const { return hash_; }
  std::string HexDigest() const;  // 16 lowercase hex digits

 private:
  uint64_t hash_ = 0xcbf29ce484222325ull;
};

// Checksum of a whole file; throws sg3d::Error naming the file if it cannot be read.
std::string FileChecksum(const std::string& path);
// Throws sg3d::Error naming the file if its checksum is not `expected` (a file that changed
// since it was recorded). An empty `expected` checks nothing.
void VerifyFileChecksum(const std::string& path, const std::string& expected);

}  // namespace sg3d
