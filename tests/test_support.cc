#include "tests/test_support.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "util/error.h"

namespace sg3d::testing {

namespace fs = std::filesystem;

TempDir::TempDir() {
  std::string tmpl = (fs::temp_directory_path() / "sg3d-test-XXXXXX").string();
  if (!mkdtemp(tmpl.data())) throw std::runtime_error("mkdtemp failed");
  path_ = tmpl;
}

TempDir::~TempDir() {
  std::error_code ec;
  fs::remove_all(path_, ec);
}

int64_t Int(db::Database& db, const std::string& sql) {
  db::Statement s = db.Prepare(sql);
  EXPECT_TRUE(s.Step()) << sql;
  return s.Int(0);
}

double Real(db::Database& db, const std::string& sql) {
  db::Statement s = db.Prepare(sql);
  EXPECT_TRUE(s.Step()) << sql;
  return s.IsNull(0) ? NAN : s.Double(0);
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const sg3d::Error& e) {
    return e.what();
  }
  return "";
}

std::string DumpRows(db::Database& db, const std::string& sql) {
  db::Statement s = db.Prepare(sql);
  std::string out;
  while (s.Step()) {
    for (int c = 0; c < s.ColumnCount(); ++c) {
      out += s.IsNull(c) ? "NULL" : s.ColumnType(c) == 2 ? std::to_string(s.Double(c)) : s.Text(c);
      out += '|';
    }
    out += '\n';
  }
  return out;
}

std::map<std::string, std::string> DumpTables(db::Database& db,
                                              const std::vector<std::string>& queries) {
  std::map<std::string, std::string> t;
  for (const std::string& q : queries) t[q] = DumpRows(db, q);
  return t;
}

void ExpectSameTables(const std::map<std::string, std::string>& a,
                      const std::map<std::string, std::string>& b) {
  for (const auto& [q, rows] : a) EXPECT_EQ(rows, b.at(q)) << q;
}

std::string ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

size_t Lines(const std::string& text) { return std::count(text.begin(), text.end(), '\n'); }

void WriteFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

CommandResult RunSg3d(const std::string& args) {
  return RunCommand(std::string(SG3D_BINARY) + " " + args);
}

std::string ShellQuote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

CommandResult RunCommand(const std::string& command) {
  TempDir tmp;
  const std::string out = tmp / "out", err = tmp / "err";
  const std::string cmd = command + " >" + out + " 2>" + err + " </dev/null";
  const int status = std::system(cmd.c_str());
  CommandResult r;
  r.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : 128;
  r.out = ReadFile(out);
  r.err = ReadFile(err);
  return r;
}

Mesh BoxMesh(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi) {
  Mesh m;
  for (int i = 0; i < 8; ++i) {
    m.vertices.push_back(static_cast<float>((i & 1) ? hi.x() : lo.x()));
    m.vertices.push_back(static_cast<float>((i & 2) ? hi.y() : lo.y()));
    m.vertices.push_back(static_cast<float>((i & 4) ? hi.z() : lo.z()));
  }
  // Vertex i has x from bit 0, y from bit 1, z from bit 2. Quads listed counter-clockwise
  // seen from outside.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    m.faces.insert(m.faces.end(), {uint32_t(q[0]), uint32_t(q[1]), uint32_t(q[2])});
    m.faces.insert(m.faces.end(), {uint32_t(q[0]), uint32_t(q[2]), uint32_t(q[3])});
  }
  return m;
}

void AddQuad(Mesh* m, const Eigen::Vector3d& o, const Eigen::Vector3d& u, const Eigen::Vector3d& v,
             double step) {
  const int nu = std::max(1, static_cast<int>(std::ceil(u.norm() / step)));
  const int nv = std::max(1, static_cast<int>(std::ceil(v.norm() / step)));
  const uint32_t base = static_cast<uint32_t>(m->NumVertices());
  for (int j = 0; j <= nv; ++j) {
    for (int i = 0; i <= nu; ++i) {
      const Eigen::Vector3d p = o + u * (double(i) / nu) + v * (double(j) / nv);
      for (int k = 0; k < 3; ++k) m->vertices.push_back(static_cast<float>(p[k]));
    }
  }
  for (int j = 0; j < nv; ++j) {
    for (int i = 0; i < nu; ++i) {
      const uint32_t a = base + j * (nu + 1) + i, b = a + 1, c = a + nu + 1, d = c + 1;
      m->faces.insert(m->faces.end(), {a, b, d, a, d, c});
    }
  }
}

void AddWall(Mesh* m, double x0, double y0, double x1, double y1, double z0, double h) {
  const Eigen::Vector3d a(x0, y0, z0), d(x1 - x0, y1 - y0, 0), up(0, 0, h);
  AddQuad(m, a, d, up);
  AddQuad(m, a, up, d);
}

}  // namespace sg3d::testing
