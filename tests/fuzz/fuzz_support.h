// Shared by the libFuzzer targets: run a parser on the input and treat sg3d::Error (bad input,
// reported as one clear line) as the expected outcome. Anything else — a sanitizer report, a
// signal, another exception, an internal error — is a finding.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include "util/error.h"

namespace sg3d::fuzz {

template <typename F>
void Expect(F&& f) {
  try {
    f();
  } catch (const InternalError& e) {
    std::fprintf(stderr, "internal error on fuzz input: %s\n", e.what());
    std::abort();
  } catch (const Error&) {
    // Refused with a message: what bad input must get.
  }
}

// A scratch file for parsers that take a path, in a folder of this process's own that is
// removed when it exits.
inline std::string Scratch(const std::string& name, const uint8_t* data, size_t size) {
  struct Dir {
    std::string path = (std::filesystem::temp_directory_path() /
                        ("sg3d-fuzz-" + std::to_string(static_cast<long>(getpid()))))
                           .string();
    Dir() { std::filesystem::create_directories(path); }
    ~Dir() {
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
    }
  };
  static const Dir dir;
  const std::string path = dir.path + "/" + name;
  std::ofstream(path, std::ios::binary)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  return path;
}

}  // namespace sg3d::fuzz
