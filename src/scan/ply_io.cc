// PLY reader and writer. Reference: Paul Bourke's PLY format description. Every element of
// the file is parsed (unknown ones are skipped), so truncation is caught wherever it happens.
#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

#include "scan/mesh_io.h"
#include "util/error.h"
#include "util/limits.h"

namespace sg3d {
namespace {

enum class Type { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

bool ParseType(const std::string& s, Type* t) {
  static const std::pair<const char*, Type> kNames[] = {
      {"char", Type::kInt8},      {"int8", Type::kInt8},       {"uchar", Type::kUint8},
      {"uint8", Type::kUint8},    {"short", Type::kInt16},     {"int16", Type::kInt16},
      {"ushort", Type::kUint16},  {"uint16", Type::kUint16},   {"int", Type::kInt32},
      {"int32", Type::kInt32},    {"uint", Type::kUint32},     {"uint32", Type::kUint32},
      {"float", Type::kFloat32},  {"float32", Type::kFloat32}, {"double", Type::kFloat64},
      {"float64", Type::kFloat64}};
  for (const auto& [name, type] : kNames) {
    if (s == name) {
      *t = type;
      return true;
    }
  }
  return false;
}

size_t TypeSize(Type t) {
  switch (t) {
    case Type::kInt8:
    case Type::kUint8:
      return 1;
    case Type::kInt16:
    case Type::kUint16:
      return 2;
    case Type::kInt32:
    case Type::kUint32:
    case Type::kFloat32:
      return 4;
    case Type::kFloat64:
      return 8;
  }
  return 0;
}

struct Property {
  std::string name;
  bool is_list = false;
  Type count_type = Type::kUint8;
  Type type = Type::kFloat32;
};

struct Element {
  std::string name;
  size_t count = 0;
  std::vector<Property> properties;
};

enum class Encoding { kAscii, kLittle, kBig };

// Reads values one at a time from the body, in any encoding, with bounds checks.
class BodyReader {
 public:
  BodyReader(const std::string& path, const std::vector<char>& data, size_t pos, Encoding enc)
      : path_(path), data_(data), pos_(pos), enc_(enc) {}

  void SetWhere(const std::string& element, size_t row) {
    element_ = element;
    row_ = row;
  }

  size_t pos() const { return pos_; }

  // A list's length: a whole number no larger than the bytes left (each item takes at least
  // one), read as the list's count type.
  size_t ReadListLength(const Property& p) {
    const double n = Read(p.count_type);
    if (!(n >= 0) || n != std::floor(n)) {
      Fail(path_, ": element '", element_, "' row ", row_, ": bad list length ", n);
    }
    if (n > static_cast<double>(data_.size() - pos_)) Truncated();  // more items than bytes
    return static_cast<size_t>(n);
  }

  double Read(Type t) {
    if (enc_ == Encoding::kAscii) return ReadAscii(t);
    const size_t n = TypeSize(t);
    if (pos_ + n > data_.size()) Truncated();
    unsigned char b[8];
    std::memcpy(b, data_.data() + pos_, n);
    pos_ += n;
    const bool swap = (enc_ == Encoding::kBig) != (std::endian::native == std::endian::big);
    if (swap) std::reverse(b, b + n);
    switch (t) {
      case Type::kInt8:
        return static_cast<int8_t>(b[0]);
      case Type::kUint8:
        return b[0];
      case Type::kInt16: {
        int16_t v;
        std::memcpy(&v, b, 2);
        return v;
      }
      case Type::kUint16: {
        uint16_t v;
        std::memcpy(&v, b, 2);
        return v;
      }
      case Type::kInt32: {
        int32_t v;
        std::memcpy(&v, b, 4);
        return v;
      }
      case Type::kUint32: {
        uint32_t v;
        std::memcpy(&v, b, 4);
        return v;
      }
      case Type::kFloat32: {
        float v;
        std::memcpy(&v, b, 4);
        return v;
      }
      case Type::kFloat64: {
        double v;
        std::memcpy(&v, b, 8);
        return v;
      }
    }
    return 0;
  }

 private:
  // One token, read strictly as the property's type: an integer type takes decimal integers
  // only; a float type takes decimal numbers (no hexadecimal). A float may be nan or inf, as in
  // a binary file: ValidateMesh names the vertex and coordinate that is not finite.
  double ReadAscii(Type t) {
    while (pos_ < data_.size() && std::isspace(static_cast<unsigned char>(data_[pos_]))) ++pos_;
    if (pos_ >= data_.size()) Truncated();
    size_t end = pos_;
    while (end < data_.size() && !std::isspace(static_cast<unsigned char>(data_[end]))) ++end;
    const char* first = data_.data() + pos_;
    const char* last = data_.data() + end;
    pos_ = end;
    const bool integer = t != Type::kFloat32 && t != Type::kFloat64;
    double v = 0;
    std::from_chars_result r{};
    if (integer) {
      long long i = 0;
      r = std::from_chars(first, last, i);
      v = static_cast<double>(i);
    } else {
      r = std::from_chars(first, last, v, std::chars_format::general);
    }
    if (r.ec != std::errc() || r.ptr != last) {
      Fail(path_, ": element '", element_, "' row ", row_, ": '", std::string(first, last),
           "' is not ", integer ? "an integer" : "a number");
    }
    return v;
  }

  [[noreturn]] void Truncated() const {
    Fail(path_, ": file ends inside element '", element_, "' (row ", row_,
         "): the PLY file is truncated");
  }

  const std::string& path_;
  const std::vector<char>& data_;
  size_t pos_;
  Encoding enc_;
  std::string element_;
  size_t row_ = 0;
};

}  // namespace

Mesh ReadPly(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) Fail(path, ": cannot open mesh file");
  const std::vector<char> data((std::istreambuf_iterator<char>(in)),
                               std::istreambuf_iterator<char>());
  return ParsePly(data, path);
}

Mesh ParsePly(const std::vector<char>& data, const std::string& path) {
  // Header: lines up to "end_header".
  size_t pos = 0;
  auto next_line = [&](std::string* line) {
    if (pos >= data.size()) return false;
    size_t end = pos;
    while (end < data.size() && data[end] != '\n') ++end;
    *line = std::string(data.data() + pos, end - pos);
    if (!line->empty() && line->back() == '\r') line->pop_back();
    pos = end + 1;
    return true;
  };
  std::string line;
  if (!next_line(&line) || line != "ply") Fail(path, ": not a PLY file (no 'ply' magic line)");
  Encoding enc = Encoding::kAscii;
  bool have_format = false, have_end = false;
  std::vector<Element> elements;
  while (next_line(&line)) {
    std::istringstream ls(line);
    std::string word;
    ls >> word;
    if (word == "format") {
      std::string f;
      ls >> f;
      if (f == "ascii")
        enc = Encoding::kAscii;
      else if (f == "binary_little_endian")
        enc = Encoding::kLittle;
      else if (f == "binary_big_endian")
        enc = Encoding::kBig;
      else
        Fail(path, ": header: unknown format '", f, "'");
      have_format = true;
    } else if (word == "element") {
      Element e;
      std::string count, extra;
      ls >> e.name >> count >> extra;
      uint64_t n = 0;
      const auto r = std::from_chars(count.data(), count.data() + count.size(), n);
      if (e.name.empty() || count.empty() || !extra.empty() || r.ec != std::errc() ||
          r.ptr != count.data() + count.size()) {
        Fail(path, ": header: malformed line '", line, "' (expected: element NAME COUNT)");
      }
      e.count = n;
      elements.push_back(e);
    } else if (word == "property") {
      if (elements.empty()) Fail(path, ": header: property before any element");
      Property p;
      std::string t;
      ls >> t;
      if (t == "list") {
        std::string ct, it;
        ls >> ct >> it >> p.name;
        p.is_list = true;
        if (!ParseType(ct, &p.count_type) || !ParseType(it, &p.type)) {
          Fail(path, ": header: unknown type in '", line, "'");
        }
      } else {
        ls >> p.name;
        if (!ParseType(t, &p.type)) Fail(path, ": header: unknown type in '", line, "'");
      }
      if (p.name.empty()) Fail(path, ": header: malformed line '", line, "'");
      elements.back().properties.push_back(p);
    } else if (word == "end_header") {
      have_end = true;
      break;
    } else if (word != "comment" && word != "obj_info" && !word.empty()) {
      Fail(path, ": header: unexpected line '", line, "'");
    }
  }
  if (!have_format) Fail(path, ": header: no 'format' line");
  if (!have_end) Fail(path, ": header: no 'end_header' line (truncated?)");
  // The counts must fit the body before anything is allocated for them: each row takes at
  // least its fixed-size properties and list counts (binary), or one character and a separator
  // per value (ASCII).
  const uint64_t body_bytes = data.size() - std::min(pos, data.size());
  uint64_t need = 0;
  for (const Element& e : elements) {
    uint64_t row = 0;
    for (const Property& p : e.properties) {
      row += enc == Encoding::kAscii ? 2 : TypeSize(p.is_list ? p.count_type : p.type);
    }
    if (e.name == "vertex" && e.count > limits::kMaxVertices) {
      Fail(path, ": header: ", e.count, " vertices is over the limit of ", limits::kMaxVertices);
    }
    if (e.name == "face" && e.count > limits::kMaxFaces) {
      Fail(path, ": header: ", e.count, " faces is over the limit of ", limits::kMaxFaces);
    }
    if (row > 0 && e.count > (body_bytes - std::min(need, body_bytes)) / row + 1) {
      Fail(path, ": header declares ", e.count, " ", e.name, " rows, but the ", body_bytes,
           "-byte body holds at most ", body_bytes / row,
           ": the PLY file is truncated or its header is wrong");
    }
    need += e.count * row;
  }

  Mesh mesh;
  bool have_vertex = false, have_face = false;
  BodyReader body(path, data, pos, enc);
  for (const Element& e : elements) {
    if (e.name == "vertex") {
      have_vertex = true;
      int ix = -1, iy = -1, iz = -1, ir = -1, ig = -1, ib = -1;
      for (size_t k = 0; k < e.properties.size(); ++k) {
        const std::string& n = e.properties[k].name;
        if (e.properties[k].is_list) continue;
        if (n == "x") ix = static_cast<int>(k);
        if (n == "y") iy = static_cast<int>(k);
        if (n == "z") iz = static_cast<int>(k);
        if (n == "red" || n == "r") ir = static_cast<int>(k);
        if (n == "green" || n == "g") ig = static_cast<int>(k);
        if (n == "blue" || n == "b") ib = static_cast<int>(k);
      }
      if (ix < 0 || iy < 0 || iz < 0) {
        Fail(path, ": element 'vertex' lacks one of the properties x, y, z");
      }
      const bool colors = ir >= 0 && ig >= 0 && ib >= 0;
      mesh.vertices.resize(3 * e.count);
      if (colors) mesh.vertex_colors.resize(3 * e.count);
      std::vector<double> row(e.properties.size());
      for (size_t i = 0; i < e.count; ++i) {
        body.SetWhere(e.name, i);
        for (size_t k = 0; k < e.properties.size(); ++k) {
          const Property& p = e.properties[k];
          if (p.is_list) {
            const size_t n = body.ReadListLength(p);
            for (size_t j = 0; j < n; ++j) body.Read(p.type);
          } else {
            row[k] = body.Read(p.type);
          }
        }
        for (int c = 0; c < 3; ++c) {
          // A finite double beyond float's range has no float (converting it is undefined);
          // nan and inf pass on for ValidateMesh to name.
          const double v = row[c == 0 ? ix : c == 1 ? iy : iz];
          if (std::isfinite(v) && std::abs(v) > std::numeric_limits<float>::max()) {
            Fail(path, ": vertex ", i, ": coordinate ", "xyz"[c], " is ", v,
                 ", beyond a float and the coordinate limit of ±1e6 m");
          }
          mesh.vertices[3 * i + c] = static_cast<float>(v);
        }
        if (colors) {
          const bool unit =
              e.properties[ir].type == Type::kFloat32 || e.properties[ir].type == Type::kFloat64;
          const int idx[3] = {ir, ig, ib};
          for (int c = 0; c < 3; ++c) {
            const double v = row[idx[c]] * (unit ? 255.0 : 1.0);
            if (std::isnan(v)) Fail(path, ": vertex ", i, ": colour is not a number");
            mesh.vertex_colors[3 * i + c] = static_cast<uint8_t>(std::clamp(v, 0.0, 255.0));
          }
        }
      }
    } else if (e.name == "face") {
      have_face = true;
      int iv = -1;
      for (size_t k = 0; k < e.properties.size(); ++k) {
        const Property& p = e.properties[k];
        if (p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index")) {
          iv = static_cast<int>(k);
        }
      }
      if (iv < 0) Fail(path, ": element 'face' lacks the list property vertex_indices");
      std::vector<std::vector<double>*> props(e.properties.size(), nullptr);
      for (size_t k = 0; k < e.properties.size(); ++k) {
        if (!e.properties[k].is_list) props[k] = &mesh.face_properties[e.properties[k].name];
      }
      mesh.faces.reserve(3 * e.count);
      std::vector<uint32_t> poly;
      std::vector<double> scalars(e.properties.size());
      for (size_t i = 0; i < e.count; ++i) {
        body.SetWhere(e.name, i);
        poly.clear();
        for (size_t k = 0; k < e.properties.size(); ++k) {
          const Property& p = e.properties[k];
          if (p.is_list) {
            const size_t n = body.ReadListLength(p);
            for (size_t j = 0; j < n; ++j) {
              const double v = body.Read(p.type);
              if (static_cast<int>(k) == iv) {
                if (!(v >= 0 && v <= 4294967295.0) || v != std::floor(v)) {
                  Fail(path, ": face ", i, ": vertex index ", v, " is not a vertex index");
                }
                poly.push_back(static_cast<uint32_t>(v));
              }
            }
          } else {
            scalars[k] = body.Read(p.type);
          }
        }
        if (poly.size() < 3) Fail(path, ": face ", i, ": has ", poly.size(), " vertices, need 3");
        for (size_t j = 1; j + 1 < poly.size(); ++j) {
          mesh.faces.insert(mesh.faces.end(), {poly[0], poly[j], poly[j + 1]});
          for (size_t k = 0; k < props.size(); ++k) {
            if (props[k]) props[k]->push_back(scalars[k]);
          }
        }
      }
    } else if (!e.properties.empty()) {  // rows without properties hold nothing to read
      for (size_t i = 0; i < e.count; ++i) {
        body.SetWhere(e.name, i);
        for (const Property& p : e.properties) {
          if (p.is_list) {
            const size_t n = body.ReadListLength(p);
            for (size_t j = 0; j < n; ++j) body.Read(p.type);
          } else {
            body.Read(p.type);
          }
        }
      }
    }
  }
  // Nothing may follow the last element: more data means the header's counts are wrong (a
  // file whose header says 256 faces over a body of 46 783 would lose the rest silently).
  size_t end = body.pos();
  if (enc == Encoding::kAscii) {
    while (end < data.size() && std::isspace(static_cast<unsigned char>(data[end]))) ++end;
  }
  if (end < data.size()) {
    Fail(path, ": ", data.size() - end, " bytes follow the last element the header declares",
         " (element '", elements.empty() ? "" : elements.back().name,
         "'): the header's counts do not match the body");
  }
  if (!have_vertex) Fail(path, ": no 'vertex' element");
  if (!have_face) Fail(path, ": no 'face' element");
  return mesh;
}

void WritePly(const Mesh& mesh, const std::string& path, PlyFormat format,
              const std::vector<std::string>& int_face_properties) {
  auto is_int = [&](const std::string& name) {
    return std::find(int_face_properties.begin(), int_face_properties.end(), name) !=
           int_face_properties.end();
  };
  std::ofstream out(path, std::ios::binary);
  if (!out) Fail(path, ": cannot open for writing");
  const bool ascii = format == PlyFormat::kAscii;
  const bool colors = !mesh.vertex_colors.empty();
  out << "ply\nformat " << (ascii ? "ascii" : "binary_little_endian") << " 1.0\n"
      << "comment written by sg3d\n"
      << "element vertex " << mesh.NumVertices() << "\n"
      << "property float x\nproperty float y\nproperty float z\n";
  if (colors) out << "property uchar red\nproperty uchar green\nproperty uchar blue\n";
  out << "element face " << mesh.NumFaces() << "\n"
      << "property list uchar int vertex_indices\n";
  for (const auto& [name, values] : mesh.face_properties) {
    SG3D_CHECK(values.size() == mesh.NumFaces(), "face property ", name);
    out << "property " << (is_int(name) ? "int " : "double ") << name << "\n";
  }
  out << "end_header\n";
  static_assert(std::endian::native == std::endian::little, "binary PLY writer assumes LE");
  std::string buf;
  auto put = [&](const auto& v) { buf.append(reinterpret_cast<const char*>(&v), sizeof v); };
  if (ascii) out.precision(9);
  for (size_t i = 0; i < mesh.NumVertices(); ++i) {
    if (ascii) {
      out << mesh.vertices[3 * i] << ' ' << mesh.vertices[3 * i + 1] << ' '
          << mesh.vertices[3 * i + 2];
      if (colors) {
        for (int c = 0; c < 3; ++c) out << ' ' << int(mesh.vertex_colors[3 * i + c]);
      }
      out << '\n';
    } else {
      put(mesh.vertices[3 * i]);
      put(mesh.vertices[3 * i + 1]);
      put(mesh.vertices[3 * i + 2]);
      if (colors) {
        for (int c = 0; c < 3; ++c) put(mesh.vertex_colors[3 * i + c]);
      }
    }
  }
  for (size_t f = 0; f < mesh.NumFaces(); ++f) {
    if (ascii) {
      out << "3 " << mesh.faces[3 * f] << ' ' << mesh.faces[3 * f + 1] << ' '
          << mesh.faces[3 * f + 2];
      for (const auto& [name, values] : mesh.face_properties) out << ' ' << values[f];
      out << '\n';
    } else {
      put(uint8_t{3});
      for (int k = 0; k < 3; ++k) put(static_cast<int32_t>(mesh.faces[3 * f + k]));
      for (const auto& [name, values] : mesh.face_properties) {
        if (is_int(name)) {
          put(static_cast<int32_t>(values[f]));
        } else {
          put(values[f]);
        }
      }
    }
  }
  out.write(buf.data(), static_cast<std::streamsize>(buf.size()));
  if (!out) Fail(path, ": write failed");
}

}  // namespace sg3d
