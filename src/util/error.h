// Errors: one exception type for bad input and broken invariants inside the library.
// The CLI catches it at the top and prints what() as its one line.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace sg3d {

// Bad input (a file, a field, a value) or a failed operation. The message is meant for people:
// it names the file and the field and says what was expected.
class Error : public std::runtime_error {
 public:
  explicit Error(const std::string& message) : std::runtime_error(message) {}
};

// A broken internal invariant: a bug, not bad input. Carries file:line.
class InternalError : public std::logic_error {
 public:
  InternalError(const char* file, int line, const std::string& message);
};

namespace detail {
template <typename... Args>
std::string Concat(const Args&... args) {
  std::ostringstream out;
  (out << ... << args);
  return out.str();
}
}  // namespace detail

// Throws sg3d::Error with the streamed arguments as message.
template <typename... Args>
[[noreturn]] void Fail(const Args&... args) {
  throw Error(detail::Concat(args...));
}

}  // namespace sg3d

#define SG3D_CHECK(cond, ...)                                                                     \
  do {                                                                                            \
    if (!(cond))                                                                                  \
      throw ::sg3d::InternalError(                                                                \
          __FILE__, __LINE__, ::sg3d::detail::Concat("check failed: " #cond " ", ##__VA_ARGS__)); \
  } while (0)
