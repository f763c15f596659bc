#include "util/json_fields.h"

#include <cmath>

#include "util/error.h"

namespace sg3d::json_fields {

const char* TypeName(const Json& j) {
  switch (j.type()) {
    case Json::value_t::null:
      return "null";
    case Json::value_t::object:
      return "object";
    case Json::value_t::array:
      return "array";
    case Json::value_t::string:
      return "string";
    case Json::value_t::boolean:
      return "boolean";
    case Json::value_t::number_integer:
    case Json::value_t::number_unsigned:
      return "integer";
    case Json::value_t::number_float:
      return "number";
    default:
      return "invalid value";
  }
}

void Ctx::Fail(const std::string& expected, const Json& got) const {
  // The value too, when it is short enough to read in one line.
  std::string value = got.is_structured() ? "" : got.dump();
  if (value.size() > 40) value = value.substr(0, 40) + "…";
  sg3d::Fail(file, ": ", path, ": expected ", expected, ", got ", TypeName(got),
             value.empty() ? "" : " " + value);
}

void Ctx::FailMessage(const std::string& message) const {
  sg3d::Fail(file, ": ", path, ": ", message);
}

const Json& Required(const Json& obj, const Ctx& ctx, const std::string& key) {
  auto it = obj.find(key);
  if (it == obj.end()) ctx.Key(key).FailMessage("required field is missing");
  return *it;
}

bool Has(const Json& obj, const std::string& key) { return obj.contains(key); }

std::string String(const Json& j, const Ctx& ctx) {
  if (!j.is_string()) ctx.Fail("a string", j);
  return j.get<std::string>();
}

double Number(const Json& j, const Ctx& ctx) {
  if (!j.is_number()) ctx.Fail("a number", j);
  const double v = j.get<double>();
  if (!std::isfinite(v)) ctx.FailMessage("expected a finite number");
  return v;
}

int PositiveInt(const Json& j, const Ctx& ctx) {
  if (!j.is_number_integer() || j.get<long long>() <= 0 || j.get<long long>() > (1 << 30)) {
    ctx.Fail("a positive integer", j);
  }
  return j.get<int>();
}

const Json& Array(const Json& j, const Ctx& ctx) {
  if (!j.is_array()) ctx.Fail("an array", j);
  return j;
}

const Json& Object(const Json& j, const Ctx& ctx) {
  if (!j.is_object()) ctx.Fail("an object", j);
  return j;
}

OptionsJson::OptionsJson(const std::string& what, const std::string& text)
    : ctx_{what, ""}, json_(Json::parse(text, DepthLimit(what), false)) {
  if (!json_.is_object()) ctx_.FailMessage("expected a JSON object of options, got '" + text + "'");
}

OptionsJson OptionsJson::Sub(const std::string& key) const {
  if (!json_.contains(key)) return {ctx_.Key(key), Json::object()};
  const Json& v = json_.at(key);
  if (!v.is_object()) ctx_.Key(key).Fail("an object", v);
  return {ctx_.Key(key), v};
}

}  // namespace sg3d::json_fields
