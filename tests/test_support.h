// Shared helpers for the tests: temporary folders, running the real sg3d binary, small meshes.
#pragma once

#include <cstdint>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "db/database.h"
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
// Any shell command line, e.g. the stock sqlite3 shell.
CommandResult RunCommand(const std::string& command);
// Single-quotes `s` for the shell.
std::string ShellQuote(const std::string& s);

// The first column of the first row of `sql` as an integer, or as a real (NaN for NULL).
// A query that returns no row fails the test.
int64_t Int(db::Database& db, const std::string& sql);
double Real(db::Database& db, const std::string& sql);
// The message of the sg3d::Error that `f` throws, or "" if it throws none.
std::string ErrorOf(const std::function<void()>& f);
// Every row of a query as text ('|' between columns, NULL for null, reals as std::to_string),
// for comparing tables before and after; and each of `queries` so, keyed by the query.
std::string DumpRows(db::Database& db, const std::string& sql);
std::map<std::string, std::string> DumpTables(db::Database& db,
                                              const std::vector<std::string>& queries);
// Each table of `a` as in `b` (a gtest expectation per query).
void ExpectSameTables(const std::map<std::string, std::string>& a,
                      const std::map<std::string, std::string>& b);

std::string ReadFile(const std::string& path);
// Number of newline characters: an error report must be exactly one line.
size_t Lines(const std::string& text);
void WriteFile(const std::string& path, const std::string& text);

// Axis-aligned box [lo, hi] as 12 outward-facing triangles (8 shared vertices).
Mesh BoxMesh(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi);

// Appends the rectangle o + s u + t v (s, t in [0, 1]) as triangles no longer than `step` m
// along u and v, facing u × v.
void AddQuad(Mesh* m, const Eigen::Vector3d& o, const Eigen::Vector3d& u, const Eigen::Vector3d& v,
             double step = 0.25);
// A vertical wall from (x0, y0) to (x1, y1), both faces, from z0 up h metres.
void AddWall(Mesh* m, double x0, double y0, double x1, double y1, double z0, double h);

}  // namespace sg3d::testing
