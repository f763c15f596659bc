#include "detect/tfjs_graph.h"

#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>

#include "util/error.h"

namespace sg3d::tfjs {
namespace {

std::string Strip(std::string s) {
  if (!s.empty() && s[0] == '^') s.erase(0, 1);
  return s.substr(0, s.find(':'));
}

float HalfToFloat(uint16_t h) {
  const uint32_t sign = (h & 0x8000u) << 16;
  uint32_t exp = (h >> 10) & 0x1f, mant = h & 0x3ff, bits;
  if (exp == 0) {
    if (mant == 0) {
      bits = sign;
    } else {  // subnormal: normalise
      exp = 127 - 15 + 1;
      while (!(mant & 0x400)) {
        mant <<= 1;
        --exp;
      }
      bits = sign | (exp << 23) | ((mant & 0x3ff) << 13);
    }
  } else if (exp == 31) {
    bits = sign | 0x7f800000u | (mant << 13);
  } else {
    bits = sign | ((exp + 127 - 15) << 23) | (mant << 13);
  }
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

std::map<std::string, Tensor> ReadWeights(const Json& model, const std::string& json_path,
                                          const std::string& bin_path) {
  std::ifstream in(bin_path, std::ios::binary);
  std::vector<char> bin((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::map<std::string, Tensor> out;
  size_t pos = 0;
  for (const auto& group : model["weightsManifest"]) {
    for (const auto& w : group["weights"]) {
      Tensor t;
      size_t n = 1;
      for (const auto& d : w["shape"]) {
        t.shape.push_back(d.get<int>());
        n *= d.get<size_t>();
      }
      const bool half = w.contains("quantization") &&
                        w["quantization"].value("dtype", std::string()) == "float16";
      const std::string dtype = w["dtype"].get<std::string>();
      const size_t bytes = n * (half ? 2 : 4);
      if (pos + bytes > bin.size()) {
        Fail(bin_path, ": ends inside weight '", w["name"].get<std::string>(), "' (truncated)");
      }
      t.values.resize(n);
      for (size_t i = 0; i < n; ++i) {
        const char* p = bin.data() + pos + i * (half ? 2 : 4);
        if (half) {
          uint16_t h;
          std::memcpy(&h, p, 2);
          t.values[i] = HalfToFloat(h);
        } else if (dtype == "int32") {
          int32_t v;
          std::memcpy(&v, p, 4);
          t.values[i] = static_cast<float>(v);
        } else if (dtype == "float32") {
          std::memcpy(&t.values[i], p, 4);
        } else {
          Fail(json_path, ": weight '", w["name"].get<std::string>(), "': dtype ", dtype,
               " not supported");
        }
      }
      pos += bytes;
      out[w["name"].get<std::string>()] = std::move(t);
    }
  }
  if (pos != bin.size()) Fail(bin_path, ": ", bin.size() - pos, " bytes left over");
  return out;
}

// A string attribute (tfjs stores them base64-encoded); empty if absent.
std::string Attr(const Json& node, const char* key) {
  const auto& a = node["attr"];
  if (!a.contains(key) || !a[key].contains("s")) return "";
  // tfjs stores strings base64-encoded.
  static const std::string kChars =
      "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  const std::string in = a[key]["s"].get<std::string>();
  std::string out;
  int val = 0, bits = -8;
  for (char c : in) {
    const auto pos = kChars.find(c);
    if (pos == std::string::npos) break;
    val = (val << 6) + static_cast<int>(pos);
    bits += 6;
    if (bits >= 0) {
      out.push_back(static_cast<char>((val >> bits) & 0xff));
      bits -= 8;
    }
  }
  return out;
}

// The ops of a _Fused* node (BiasAdd, Relu, Relu6, ...).
std::vector<std::string> FusedOps(const Json& node) {
  std::vector<std::string> ops;
  if (!node["attr"].contains("fused_ops")) return ops;
  for (const auto& s : node["attr"]["fused_ops"]["list"].value("s", Json::array())) {
    Json tmp;
    tmp["attr"]["x"]["s"] = s;
    ops.push_back(Attr(tmp, "x"));
  }
  return ops;
}

// An integer list attribute (strides, dilations).
std::vector<int> IntList(const Json& node, const char* key) {
  std::vector<int> out;
  if (!node["attr"].contains(key)) return out;
  for (const auto& v : node["attr"][key]["list"].value("i", Json::array())) {
    out.push_back(std::stoi(v.get<std::string>()));
  }
  return out;
}

}  // namespace

Graph::Graph(const std::string& json_path, const std::string& bin_path) : json_path_(json_path) {
  std::ifstream in(json_path);
  try {
    model_ = Json::parse(in);
  } catch (const Json::exception& e) {
    Fail(json_path, ": not valid JSON: ", e.what());
  }
  weights_ = ReadWeights(model_, json_path, bin_path);
  for (const auto& n : model_["modelTopology"]["node"]) nodes_[n["name"].get<std::string>()] = &n;
}

const Json& Graph::Node(const std::string& name) const {
  auto it = nodes_.find(name);
  if (it == nodes_.end()) Fail(json_path_, ": graph has no node '", name, "'");
  return *it->second;
}

const Tensor& Graph::Weight(const std::string& name) const {
  auto it = weights_.find(name);
  if (it == weights_.end()) Fail(json_path_, ": no weights for '", name, "'");
  return it->second;
}

std::vector<std::string> Graph::Inputs(const Json& node) const {
  std::vector<std::string> in;
  for (const auto& i : node.value("input", Json::array()))
    in.push_back(Strip(i.get<std::string>()));
  return in;
}

size_t Graph::InputSide() const {
  for (const auto& [name, n] : nodes_) {
    if ((*n)["op"] != "Placeholder") continue;
    const Json& dims = (*n)["attr"]["shape"]["shape"]["dim"];
    if (dims.size() == 4 && dims[1] == dims[2] && dims[3]["size"] == "3") {
      return std::stoul(dims[1]["size"].get<std::string>());
    }
    Fail(json_path_, ": placeholder '", name, "': expected an N × S × S × 3 image input");
  }
  Fail(json_path_, ": the graph has no placeholder (input)");
}

bool Graph::IsScalar(const std::string& name, float value) const {
  if (!IsConst(name)) return false;
  const Tensor& t = Weight(name);
  // The weights are stored as float16: 1/6 reads as 0.16663.
  return t.values.size() == 1 && std::abs(t.values[0] - value) < 1e-3f * std::abs(value);
}

std::optional<std::pair<std::string, float>> Graph::OtherThan(const Json& node, float value) const {
  const std::vector<std::string> in = Inputs(node);
  if (in.size() != 2) return std::nullopt;
  for (int k = 0; k < 2; ++k) {
    if (IsScalar(in[k], value) && !IsConst(in[1 - k])) {
      return std::make_pair(in[1 - k], Weight(in[k]).values[0]);
    }
  }
  return std::nullopt;
}

std::optional<std::string> Graph::Relu6Plus3(const std::string& name) const {
  const Json& r = Node(name);
  if (r["op"] != "Relu6") return std::nullopt;
  const Json& a = Node(Inputs(r).at(0));
  if (a["op"] != "Add" && a["op"] != "AddV2") return std::nullopt;
  const auto x = OtherThan(a, 3.0f);  // 3 is exact in float16
  return x ? std::optional<std::string>(x->first) : std::nullopt;
}

std::optional<Graph::HardActivation> Graph::HardSigmoid(const Json& mul) const {
  if (mul["op"] != "Mul") return std::nullopt;
  const auto r = OtherThan(mul, 1.0f / 6);
  if (!r) return std::nullopt;
  const std::optional<std::string> x = Relu6Plus3(r->first);
  return x ? std::optional<HardActivation>({*x, r->second}) : std::nullopt;
}

std::optional<Graph::HardActivation> Graph::HardSwish(const Json& mul) const {
  if (mul["op"] != "Mul") return std::nullopt;
  const std::vector<std::string> in = Inputs(mul);
  if (in.size() != 2) return std::nullopt;
  for (int k = 0; k < 2; ++k) {
    const std::optional<std::string> x = Relu6Plus3(in[k]);
    if (!x || Node(in[1 - k])["op"] != "Mul") continue;
    const auto scaled = OtherThan(Node(in[1 - k]), 1.0f / 6);
    if (scaled && scaled->first == *x) return HardActivation{*x, scaled->second};
  }
  return std::nullopt;
}

Lowered Lower(const Graph& g, const std::vector<std::string>& outputs) {
  Lowered out;
  std::map<std::string, size_t> index;  // node name → its op
  std::function<size_t(const std::string&)> lower = [&](const std::string& name) -> size_t {
    if (const auto it = index.find(name); it != index.end()) return it->second;
    const Json& n = g.Node(name);
    const std::string type = n["op"].get<std::string>();
    const std::vector<std::string> in = g.Inputs(n);
    auto unsupported = [&](const std::string& why) {
      Fail(g.path(), ": node '", name, "' (", type, "): ", why, " not supported");
    };
    Op op;
    op.name = name;
    if (type == "Identity") {
      const size_t k = lower(in.at(0));
      index[name] = k;
      return k;
    }
    if (type == "Placeholder") {
      op.kind = Op::Kind::kInput;
    } else if (type == "_FusedConv2D" || type == "FusedDepthwiseConv2dNative" ||
               type == "Conv2D" || type == "DepthwiseConv2dNative") {
      op.kind = Op::Kind::kConv;
      op.inputs = {lower(in.at(0))};
      op.filter = &g.Weight(in.at(1));
      if (op.filter->shape.size() != 4) unsupported("a filter that is not 4-D");
      op.depthwise = type.find("Depthwise") != std::string::npos;
      const std::vector<int> strides = IntList(n, "strides");
      op.stride_h = strides.size() == 4 ? strides[1] : 1;
      op.stride_w = strides.size() == 4 ? strides[2] : 1;
      for (int d : IntList(n, "dilations")) {
        if (d != 1) unsupported("dilation");
      }
      const std::string padding = Attr(n, "padding");
      if (padding != "SAME" && padding != "VALID") unsupported("padding " + padding);
      op.same_padding = padding == "SAME";
      const size_t out_channels = static_cast<size_t>(op.filter->shape[op.depthwise ? 2 : 3]) *
                                  (op.depthwise ? op.filter->shape[3] : 1);
      for (const std::string& f : FusedOps(n)) {
        if (f == "BiasAdd") {
          op.bias = &g.Weight(in.at(2));
          if (op.bias->values.size() != out_channels) unsupported("bias size");
        } else if ((f == "Relu" || f == "Relu6") && op.activation == Op::Activation::kNone) {
          op.activation = f == "Relu" ? Op::Activation::kRelu : Op::Activation::kRelu6;
        } else {
          unsupported("fused op " + f);
        }
      }
    } else if (const auto hs = g.HardSwish(n)) {
      op.kind = Op::Kind::kHardSwish;
      op.inputs = {lower(hs->input)};
      op.c = hs->c;
    } else if (const auto hg = g.HardSigmoid(n)) {
      op.kind = Op::Kind::kHardSigmoid;
      op.inputs = {lower(hg->input)};
      op.c = hg->c;
    } else if (type == "Relu" || type == "Relu6" || type == "Sigmoid") {
      op.kind = type == "Relu"    ? Op::Kind::kRelu
                : type == "Relu6" ? Op::Kind::kRelu6
                                  : Op::Kind::kSigmoid;
      op.inputs = {lower(in.at(0))};
    } else if (type == "Add" || type == "AddV2" || type == "Mul") {
      op.kind = type == "Mul" ? Op::Kind::kMul : Op::Kind::kAdd;
      const bool c0 = g.IsConst(in.at(0)), c1 = g.IsConst(in.at(1));
      if (c0 || c1) {
        const Tensor& k = g.Weight(c0 ? in[0] : in[1]);
        if (k.values.size() != 1) unsupported("a non-scalar constant");
        op.scalar = k.values[0];
        op.inputs = {lower(c0 ? in[1] : in[0])};
      } else {
        const size_t a = lower(in[0]);
        op.inputs = {a, lower(in[1])};
      }
    } else if (type == "Mean") {
      op.kind = Op::Kind::kMean;
      if (g.Weight(in.at(1)).values != std::vector<float>{1, 2}) {
        unsupported("a mean over other axes than H, W");
      }
      if (!n["attr"].contains("keep_dims") || !n["attr"]["keep_dims"].value("b", false)) {
        unsupported("a mean without keep_dims");
      }
      op.inputs = {lower(in.at(0))};
    } else if (type == "ResizeBilinear") {
      op.kind = Op::Kind::kResize;
      op.inputs = {lower(in.at(0))};
      const Tensor& size = g.Weight(in.at(1));
      auto flag = [&](const char* key) {
        return n["attr"].contains(key) && n["attr"][key].value("b", false);
      };
      if (flag("align_corners")) unsupported("align_corners");
      op.half_pixel_centers = flag("half_pixel_centers");
      op.height = static_cast<int>(size.values.at(0));
      op.width = static_cast<int>(size.values.at(1));
    } else if (type == "ConcatV2") {
      op.kind = Op::Kind::kConcat;
      for (size_t k = 0; k + 1 < in.size(); ++k) op.inputs.push_back(lower(in[k]));
      const float axis = g.Weight(in.back()).values.at(0);
      if (axis != 3 && axis != -1) unsupported("concat over space");
    } else {
      unsupported("the op");
    }
    out.ops.push_back(std::move(op));
    return index[name] = out.ops.size() - 1;
  };
  for (const std::string& name : outputs) out.outputs.push_back(lower(name));
  return out;
}

}  // namespace sg3d::tfjs
