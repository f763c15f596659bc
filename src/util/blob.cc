#include "util/blob.h"

#include <bit>
#include <cstring>

#include "util/error.h"

namespace sg3d {
namespace {

static_assert(std::endian::native == std::endian::little ||
              std::endian::native == std::endian::big);

template <typename T>
std::string Encode(const std::vector<T>& values) {
  std::string out(values.size() * sizeof(T), '\0');
  if constexpr (std::endian::native == std::endian::little) {
    if (!values.empty()) std::memcpy(out.data(), values.data(), out.size());
  } else {
    for (size_t i = 0; i < values.size(); ++i) {
      uint32_t bits;
      std::memcpy(&bits, &values[i], 4);
      for (int b = 0; b < 4; ++b) out[i * 4 + b] = static_cast<char>((bits >> (8 * b)) & 0xff);
    }
  }
  return out;
}

template <typename T>
std::vector<T> Decode(const void* data, size_t bytes, size_t expected_count,
                      const std::string& what) {
  static_assert(sizeof(T) == 4);
  if (bytes != expected_count * sizeof(T)) {
    Fail(what, ": blob holds ", bytes, " bytes, expected ", expected_count, " values of ",
         sizeof(T), " bytes (", expected_count * sizeof(T), ")");
  }
  std::vector<T> out(expected_count);
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < expected_count; ++i) {
    uint32_t bits = uint32_t(p[4 * i]) | uint32_t(p[4 * i + 1]) << 8 |
                    uint32_t(p[4 * i + 2]) << 16 | uint32_t(p[4 * i + 3]) << 24;
    std::memcpy(&out[i], &bits, 4);
  }
  return out;
}

}  // namespace

std::string EncodeFloat32(const std::vector<float>& values) { return Encode(values); }
std::string EncodeUint32(const std::vector<uint32_t>& values) { return Encode(values); }

std::vector<float> DecodeFloat32(const void* data, size_t bytes, size_t expected_count,
                                 const std::string& what) {
  return Decode<float>(data, bytes, expected_count, what);
}
std::vector<uint32_t> DecodeUint32(const void* data, size_t bytes, size_t expected_count,
                                   const std::string& what) {
  return Decode<uint32_t>(data, bytes, expected_count, what);
}

}  // namespace sg3d
