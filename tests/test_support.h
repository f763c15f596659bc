// Shared helpers for the tests: temporary folders, running the real sg3d binary, small meshes.
#pragma once

#include <string>

#include "geometry/mesh.h"

namespace sg3d::testing {

// A fresh empty folder under the system temp dir, removed when the object dies.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  const std::string& path() const { return path_; }
  std::string operator/(const std::string& name) const { return path_ + "/" + name; }

 private:
  std::string path_;
};

struct CommandResult {
  int exit_code = 0;
  std::string out, err;
};

// Runs `sg3d ARGS` (ARGS passed to the shell as written) and captures stdout and stderr.
CommandResult RunSg3d(const std::string& args);

std::string ReadFile(const std::string& path);
// Number of newline characters: an error report must be exactly one line.
size_t Lines(const std::string& text);
void WriteFile(const std::string& path, const std::string& text);

// Axis-aligned box [lo, hi] as 12 outward-facing triangles (8 shared vertices).
Mesh BoxMesh(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);

}  // namespace sg3d::testing
