// Typed access to JSON fields with errors that name the file and the field path, e.g.
// "scan.json: panoramas[2].width: expected a positive integer, got string "wide"".
// For .cc files only (scan.json, room labels, camera JSON of the query layer): nlohmann types
// stay out of the public headers.
#pragma once

#include <array>
#include <nlohmann/json.hpp>
#include <string>

namespace sg3d::json_fields {

using Json = nlohmann::json;

struct Ctx {
  std::string file;  // shown first in every message
  std::string path;  // field path so far, e.g. "panoramas[2]"

  Ctx Key(const std::string& key) const { return {file, path.empty() ? key : path + "." + key}; }
  Ctx Index(size_t i) const { return {file, path + "[" + std::to_string(i) + "]"}; }
  [[noreturn]] void Fail(const std::string& expected, const Json& got) const;
  [[noreturn]] void FailMessage(const std::string& message) const;
};

const char* TypeName(const Json& j);

const Json& Required(const Json& obj, const Ctx& ctx, const std::string& key);
bool Has(const Json& obj, const std::string& key);
std::string String(const Json& j, const Ctx& ctx);
double Number(const Json& j, const Ctx& ctx);  // finite
int PositiveInt(const Json& j, const Ctx& ctx);
const Json& Array(const Json& j, const Ctx& ctx);
const Json& Object(const Json& j, const Ctx& ctx);
template <size_t N>
std::array<double, N> Numbers(const Json& j, const Ctx& ctx) {
  if (!j.is_array() || j.size() != N) {
    ctx.Fail("an array of " + std::to_string(N) + " numbers", j);
  }
  std::array<double, N> out{};
  for (size_t i = 0; i < N; ++i) out[i] = Number(j[i], ctx.Index(i));
  return out;
}

}  // namespace sg3d::json_fields
