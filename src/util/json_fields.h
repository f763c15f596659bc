// Typed access to JSON fields with errors that name the file and the field path, e.g.
// "scan.json: panoramas[2].width: expected a positive integer, got string "wide"".
// For .cc files only (scan.json, room labels, camera JSON of the query layer, options read back
// from their JSON): nlohmann types stay out of the public headers.
#pragma once

#include <array>
#include <nlohmann/json.hpp>
#include <string>
#include <type_traits>

#include "util/error.h"
#include "util/limits.h"

namespace sg3d::json_fields {

using Json = nlohmann::json;

// A parser callback for JSON from outside: nesting deeper than limits::kMaxJsonDepth is refused
// naming `what` while the text is parsed, before the tree is deep (a 400 KB label of 200 000
// nested arrays crashed the recursive copy that followed). Pass it as parse()'s second
// argument, for nlohmann::json or ordered_json.
template <typename J = Json>
typename J::parser_callback_t DepthLimit(std::string what) {
  return [what = std::move(what)](int depth, typename J::parse_event_t event, J&) {
    if (depth >= limits::kMaxJsonDepth && (event == J::parse_event_t::object_start ||
                                            event == J::parse_event_t::array_start)) {
      sg3d::Fail(what, ": JSON nested deeper than ", limits::kMaxJsonDepth, " levels; refused");
    }
    return true;
  };
}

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

// Options read back from the text their ToJson wrote (FromJson, e.g. a stage's recorded
// parameters when an edit reruns it): a field missing keeps its default; one of the wrong type
// fails naming `what` and the field. Keys the reader does not ask for are ignored (ToJson also
// writes descriptions, such as the detector's model).
class OptionsJson {
 public:
  OptionsJson(const std::string& what, const std::string& text);
  bool Has(const std::string& key) const { return json_.contains(key); }
  std::string Text() const { return json_.dump(); }  // for a nested struct's own FromJson
  template <typename T>
  void Get(const std::string& key, T* value) const {
    if (!json_.contains(key)) return;
    const Json& v = json_.at(key);
    bool ok;
    if constexpr (std::is_same_v<T, bool>) {
      ok = v.is_boolean();
    } else if constexpr (std::is_same_v<T, std::string>) {
      ok = v.is_string();
    } else if constexpr (std::is_integral_v<T>) {
      ok = std::is_signed_v<T> ? v.is_number_integer() : v.is_number_unsigned();
    } else if constexpr (std::is_floating_point_v<T>) {
      ok = v.is_number();
    } else {
      ok = v.is_array();
    }
    if (!ok) ctx_.Key(key).Fail(Expected<T>(), v);
    try {
      *value = v.get<T>();
    } catch (const Json::exception&) {
      ctx_.Key(key).Fail(Expected<T>(), v);
    }
  }
  // The object under `key` ({} when missing); fails when it is not an object.
  OptionsJson Sub(const std::string& key) const;

 private:
  OptionsJson(Ctx ctx, Json json) : ctx_(std::move(ctx)), json_(std::move(json)) {}
  template <typename T>
  static const char* Expected() {
    if constexpr (std::is_same_v<T, bool>) return "a boolean";
    if constexpr (std::is_same_v<T, std::string>) return "a string";
    if constexpr (std::is_integral_v<T>) return "an integer";
    if constexpr (std::is_floating_point_v<T>) return "a number";
    return "an array";
  }
  Ctx ctx_;
  Json json_;
};

}  // namespace sg3d::json_fields
