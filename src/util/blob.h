// The one blob encoding of the database: little-endian arrays of fixed-width values.
// Counts are checked on read: a blob whose size is not count × element size is refused.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace sg3d {

std::string EncodeFloat32(const std::vector<float>& values);
std::string EncodeUint32(const std::vector<uint32_t>& values);

// `what` names the blob in the error message (e.g. "mesh.vertices").
std::vector<float> DecodeFloat32(const void* data, size_t bytes, size_t expected_count,
                                 const std::string& what);
std::vector<uint32_t> DecodeUint32(const void* data, size_t bytes, size_t expected_count,
                                   const std::string& what);

}  // namespace sg3d
