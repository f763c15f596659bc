#include "scan/mesh_io.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <filesystem>
#include <functional>

#include "scan/image_header.h"
#include "tests/test_support.h"
#include "util/error.h"

namespace sg3d {
namespace {

using testing::TempDir;
using testing::WriteFile;

using testing::ErrorOf;

Mesh Sample() {
  Mesh m = testing::BoxMesh({0, 0, 0}, {1, 2, 3});
  m.vertex_colors.resize(3 * m.NumVertices());
  for (size_t i = 0; i < m.vertex_colors.size(); ++i) m.vertex_colors[i] = uint8_t(i * 11);
  auto& seg = m.face_properties["face_segment"];
  for (size_t f = 0; f < m.NumFaces(); ++f) seg.push_back(double(f % 5));
  return m;
}

TEST(Ply, BinaryAndAsciiRoundTrip) {
  TempDir dir;
  const Mesh m = Sample();
  for (PlyFormat format : {PlyFormat::kBinaryLittleEndian, PlyFormat::kAscii}) {
    const std::string path = dir / "m.ply";
    WritePly(m, path, format);
    const Mesh back = ReadMesh(path);
    EXPECT_EQ(back.vertices, m.vertices);
    EXPECT_EQ(back.faces, m.faces);
    EXPECT_EQ(back.vertex_colors, m.vertex_colors);
    EXPECT_EQ(back.face_properties.at("face_segment"), m.face_properties.at("face_segment"));
  }
}

TEST(Ply, PolygonsAreFannedAndKeepTheirProperties) {
  TempDir dir;
  WriteFile(dir / "quad.ply",
            "ply\nformat ascii 1.0\ncomment a quad and a triangle\n"
            "element vertex 5\nproperty double x\nproperty double y\nproperty double z\n"
            "element face 2\nproperty list uchar uint vertex_index\nproperty int face_material\n"
            "element edge 1\nproperty int vertex1\nproperty int vertex2\n"
            "end_header\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0 0 1\n4 0 1 2 3 7\n3 0 1 4 9\n0 1\n");
  const Mesh m = ReadMesh(dir / "quad.ply");
  ASSERT_EQ(m.NumFaces(), 3u);
  EXPECT_EQ(m.faces, (std::vector<uint32_t>{0, 1, 2, 0, 2, 3, 0, 1, 4}));
  EXPECT_EQ(m.face_properties.at("face_material"), (std::vector<double>{7, 7, 9}));
}

TEST(Ply, BigEndianBinary) {
  TempDir dir;
  std::string body =
      "ply\nformat binary_big_endian 1.0\nelement vertex 3\nproperty float x\n"
      "property float y\nproperty float z\nelement face 1\n"
      "property list uchar int vertex_indices\nend_header\n";
  auto be_float = [&](float f) {
    uint32_t u;
    std::memcpy(&u, &f, 4);
    for (int k = 3; k >= 0; --k) body.push_back(char((u >> (8 * k)) & 0xff));
  };
  auto be_int = [&](int32_t v) {
    for (int k = 3; k >= 0; --k) body.push_back(char((uint32_t(v) >> (8 * k)) & 0xff));
  };
  for (float f : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 2.5f, 0.f}) be_float(f);
  body.push_back(3);
  for (int i : {0, 1, 2}) be_int(i);
  WriteFile(dir / "be.ply", body);
  const Mesh m = ReadMesh(dir / "be.ply");
  EXPECT_EQ(m.vertices[7], 2.5f);
  EXPECT_EQ(m.faces, (std::vector<uint32_t>{0, 1, 2}));
}

TEST(Ply, TruncatedFileNamesTheFileAndElement) {
  TempDir dir;
  WritePly(Sample(), dir / "full.ply");
  std::string data = testing::ReadFile(dir / "full.ply");
  WriteFile(dir / "cut.ply", data.substr(0, data.size() - 40));
  const std::string msg = ErrorOf([&] { ReadMesh(dir / "cut.ply"); });
  EXPECT_NE(msg.find("cut.ply"), std::string::npos) << msg;
  EXPECT_NE(msg.find("truncated"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'face'"), std::string::npos) << msg;
  // Cut inside the header.
  WriteFile(dir / "head.ply", data.substr(0, data.find("end_header")));
  EXPECT_NE(ErrorOf([&] { ReadMesh(dir / "head.ply"); }).find("end_header"), std::string::npos);
}

TEST(Ply, MalformedHeadersAreRefused) {
  TempDir dir;
  WriteFile(dir / "a.ply", "PLY\n");
  EXPECT_NE(ErrorOf([&] { ReadMesh(dir / "a.ply"); }).find("not a PLY"), std::string::npos);
  WriteFile(dir / "b.ply",
            "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
            "end_header\n0\n");
  EXPECT_NE(ErrorOf([&] { ReadMesh(dir / "b.ply"); }).find("x, y, z"), std::string::npos);
  WriteFile(dir / "c.ply",
            "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\n"
            "property float y\nproperty float z\nend_header\n0 0 zero\n");
  EXPECT_NE(ErrorOf([&] { ReadMesh(dir / "c.ply"); }).find("'zero' is not a number"),
            std::string::npos);
}

TEST(Obj, ReadsTrianglesQuadsAndGroups) {
  TempDir dir;
  WriteFile(dir / "m.obj",
            "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv 0 0 1\n"
            "o first\nf 1 2 3 4\no second\nf 1 2 5\n");
  const Mesh m = ReadMesh(dir / "m.obj");
  ASSERT_EQ(m.NumVertices(), 5u);
  ASSERT_EQ(m.NumFaces(), 3u);
  EXPECT_EQ(m.face_properties.at("shape"), (std::vector<double>{0, 0, 1}));
  EXPECT_EQ(m.faces[6], 0u);
  EXPECT_EQ(m.faces[8], 4u);
  EXPECT_NE(ErrorOf([&] { ReadMesh(dir / "missing.obj"); }).find("not found"), std::string::npos);
  EXPECT_NE(ErrorOf([&] { ReadMesh(dir / "m.stl"); }).find("not found"), std::string::npos);
  WriteFile(dir / "m.stl", "solid");
  EXPECT_NE(ErrorOf([&] { ReadMesh(dir / "m.stl"); }).find("unsupported"), std::string::npos);
}

TEST(Validate, NonFiniteVerticesAndBadIndices) {
  Mesh m = testing::BoxMesh({0, 0, 0}, {1, 1, 1});
  EXPECT_EQ(ValidateMesh(m, "m.ply").degenerate_faces, 0u);
  Mesh nan = m;
  nan.vertices[4] = std::nanf("");
  const std::string msg = ErrorOf([&] { ValidateMesh(nan, "m.ply"); });
  EXPECT_NE(msg.find("m.ply: vertex 1: coordinate y"), std::string::npos) << msg;
  Mesh bad = m;
  bad.faces[5] = 99;
  EXPECT_NE(
      ErrorOf([&] { ValidateMesh(bad, "m.ply"); }).find("face 1: vertex index 99 out of range"),
      std::string::npos);
  Mesh degenerate = m;
  degenerate.faces.insert(degenerate.faces.end(), {0, 0, 1, 0, 1, 1});
  EXPECT_EQ(ValidateMesh(degenerate, "m.ply").degenerate_faces, 2u);
  EXPECT_NE(ErrorOf([&] { ValidateMesh(Mesh{}, "m.ply"); }).find("no faces"), std::string::npos);
}

TEST(ImageHeader, PngAndJpegSizesAndGarbage) {
  TempDir dir;
  // A minimal PNG signature + IHDR is enough for the header reader.
  std::string png = "\x89PNG\r\n\x1a\n";
  png += std::string("\0\0\0\x0dIHDR", 8);
  png += std::string("\0\0\x08\0\0\0\x04\0", 8);  // 2048 × 1024
  png += std::string(8, '\0');
  WriteFile(dir / "a.png", png);
  const ImageHeader h = ReadImageHeader(dir / "a.png");
  EXPECT_EQ(h.format, "png");
  EXPECT_EQ(h.width, 2048);
  EXPECT_EQ(h.height, 1024);
  // JPEG: SOI, an APP0 segment, then SOF0 with height 100 and width 200.
  std::string jpg = "\xFF\xD8\xFF\xE0";
  jpg += std::string("\0\x04\0\0", 4);
  jpg += "\xFF\xC0";
  jpg += std::string("\0\x11\x08\0\x64\0\xC8", 7);
  jpg += std::string(12, '\0');
  WriteFile(dir / "a.jpg", jpg);
  const ImageHeader j = ReadImageHeader(dir / "a.jpg");
  EXPECT_EQ(j.format, "jpeg");
  EXPECT_EQ(j.width, 200);
  EXPECT_EQ(j.height, 100);
  WriteFile(dir / "a.txt", "hello world, not an image");
  EXPECT_NE(ErrorOf([&] { ReadImageHeader(dir / "a.txt"); }).find("not a PNG or JPEG"),
            std::string::npos);
}

}  // namespace
}  // namespace sg3d

namespace sg3d {
namespace {

// Issue 15: hostile headers and bodies. Each is refused with a line naming the file and what is
// wrong, before anything is allocated for the declared counts.
TEST(Ply, HostileCountsAndValuesAreRefused) {
  testing::TempDir dir;
  const std::string head = "ply\nformat ascii 1.0\nelement vertex ";
  const std::string props =
      "\nproperty float x\nproperty float y\nproperty float z\nelement face 1\n"
      "property list uchar int vertex_indices\nend_header\n";
  const std::string body = "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  auto error = [&](const std::string& name, const std::string& text) {
    testing::WriteFile(dir / name, text);
    return testing::ErrorOf([&] { ReadMesh(dir / name); });
  };
  // 3 × count wraps around 2^64: once a heap overflow.
  std::string e = error("wrap.ply", head + "6148914691236517206" + props + body);
  EXPECT_NE(e.find("over the limit"), std::string::npos) << e;
  EXPECT_NE(e.find("wrap.ply"), std::string::npos) << e;
  for (const char* n : {"10000000000", "9223372036854775807"}) {
    e = error("huge.ply", head + n + props + body);
    EXPECT_NE(e.find("over the limit"), std::string::npos) << n << ": " << e;
  }
  // 3e8 vertices in a 150-byte file: refused by the file's size, not after 3.5 GB.
  e = error("big.ply", head + "300000000" + props + body);
  EXPECT_NE(e.find("body holds at most"), std::string::npos) << e;
  e = error("float-count.ply", head + "3" + props.substr(0, props.find("element face")) +
                                   "element face 1e3\nproperty list uchar int vertex_indices\n"
                                   "end_header\n" +
                                   body);
  EXPECT_NE(e.find("malformed line 'element face 1e3'"), std::string::npos) << e;
  // Indices must be integers; coordinates finite decimals.
  e = error("nan-index.ply", head + "3" + props + "0 0 0\n1 0 0\n0 1 0\n3 nan -nan 2\n");
  EXPECT_NE(e.find("'nan' is not an integer"), std::string::npos) << e;
  e = error("hex-index.ply", head + "3" + props + "0 0 0\n1 0 0\n0 1 0\n3 1.9 0x16 2e0\n");
  EXPECT_NE(e.find("'1.9' is not an integer"), std::string::npos) << e;
  e = error("hex.ply", head + "3" + props + "0 0 0x10\n1 0 0\n0 1 0\n3 0 1 2\n");
  EXPECT_NE(e.find("'0x10' is not a number"), std::string::npos) << e;
  // A header that declares fewer faces than the body holds.
  e = error("short.ply", head + "3" + props + body + "3 0 1 2\n3 0 2 1\n");
  EXPECT_NE(e.find("follow the last element"), std::string::npos) << e;
  // An element whose rows hold no property: 1e18 of them once looped for ever (found by
  // ply_fuzz).
  testing::WriteFile(dir / "empty-rows.ply",
                     "ply\nformat ascii 1.0\nelement junk 1000000000000000000\n" +
                         props.substr(1).replace(0, 0, "element vertex 3\n") + body);
  EXPECT_EQ(ReadMesh(dir / "empty-rows.ply").NumFaces(), 1u);
  // A finite coordinate far outside any building.
  testing::WriteFile(dir / "far.ply", head + "3" + props + "1e19 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  e = testing::ErrorOf([&] { ValidateMesh(ReadMesh(dir / "far.ply"), dir / "far.ply"); });
  EXPECT_NE(e.find("outside the coordinate limit"), std::string::npos) << e;
}

TEST(Obj, MalformedLinesAreRefusedNamingTheLine) {
  testing::TempDir dir;
  const std::string ok = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  const std::pair<std::string, std::string> cases[] = {
      {ok + "v nan 0 0\nf 1 2 3\n", "m.obj:4: vertex coordinate 'nan' is not a finite number"},
      {ok + "v a b c\nf 1 2 3\n", "m.obj:4: vertex coordinate 'a'"},
      {ok + "v 1 2\nf 1 2 3\n", "m.obj:4: a vertex needs x y z, got 2 values"},
      {ok + "f 1 2\nf 1 2 3\n", "m.obj:4: a face needs 3 vertices, got 2"},
      {ok + "f\nf 1 2 3\n", "m.obj:4: a face needs 3 vertices, got 0"},
      {ok + "f 1 x 3\n", "m.obj:4: face corner 'x' is not a vertex index"},
  };
  for (const auto& [text, expected] : cases) {
    testing::WriteFile(dir / "m.obj", text);
    const std::string e = testing::ErrorOf([&] { ReadMesh(dir / "m.obj"); });
    EXPECT_NE(e.find(expected), std::string::npos) << text << "\n" << e;
  }
  testing::WriteFile(dir / "m.obj", ok + "f 1 2 3\nf 3/1 2/2 1/3\nf -1 -2 -3\n");
  EXPECT_EQ(ReadMesh(dir / "m.obj").NumFaces(), 3u);
}

}  // namespace
}  // namespace sg3d
