#include "detect/centernet.h"

#include <algorithm>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>
#include <set>

#include "util/error.h"

namespace sg3d {

std::string DefaultCenterNetDir() {
  if (const char* d = std::getenv("SG3D_MODEL_DIR"); d && *d) return d;
  const char* home = std::getenv("HOME");
  return std::string(home ? home : ".") + "/.cache/sg3d/centernet";
}

namespace {

using Json = nlohmann::json;

constexpr int kInput = 512;  // the graph's input is 1 × 512 × 512 × 3, RGB 0…255
constexpr const char* kHeatmap = "tower_0/keypoints";
constexpr const char* kBoxes = "tower_0/wh";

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

struct Tensor {
  std::vector<int> shape;
  std::vector<float> values;  // int32 weights are stored as floats too (small integers)
};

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

std::vector<int> IntList(const Json& node, const char* key) {
  std::vector<int> out;
  if (!node["attr"].contains(key)) return out;
  for (const auto& v : node["attr"][key]["list"].value("i", Json::array())) {
    out.push_back(std::stoi(v.get<std::string>()));
  }
  return out;
}

}  // namespace

struct CenterNet::Impl {
  cv::dnn::Net net;
  std::vector<std::string> labels;  // heatmap channel → COCO class name
  std::string heat_layer, box_layer;
  mutable std::mutex mutex;

  void Load(const std::string& dir) {
    const std::string json_path = dir + "/centernet.json", bin_path = dir + "/centernet.bin",
                      labels_path = dir + "/labels.ts";
    for (const auto& p : {json_path, bin_path, labels_path}) {
      if (!std::filesystem::exists(p)) {
        Fail(p, ": CenterNet model file missing (run scripts/fetch-models, or set SG3D_MODEL_DIR)");
      }
    }
    ReadLabels(labels_path);
    std::ifstream jin(json_path);
    Json model;
    try {
      model = Json::parse(jin);
    } catch (const Json::exception& e) {
      Fail(json_path, ": not valid JSON: ", e.what());
    }
    const std::map<std::string, Tensor> weights = ReadWeights(model, json_path, bin_path);
    std::map<std::string, const Json*> nodes;
    for (const auto& n : model["modelTopology"]["node"]) nodes[n["name"].get<std::string>()] = &n;
    Build(nodes, weights, json_path);
  }

  void ReadLabels(const std::string& path) {
    std::ifstream in(path);
    std::stringstream s;
    s << in.rdbuf();
    const std::string text = s.str();
    const std::regex re("class:\\s*(\\d+),\\s*label:\\s*'([^']+)'");
    labels.assign(80, "");
    for (auto it = std::sregex_iterator(text.begin(), text.end(), re); it != std::sregex_iterator();
         ++it) {
      const int c = std::stoi((*it)[1]);
      if (c < 1 || c > 80) Fail(path, ": class ", c, " out of 1..80");
      labels[c - 1] = (*it)[2];
    }
    for (size_t i = 0; i < labels.size(); ++i) {
      if (labels[i].empty()) Fail(path, ": no label for class ", i + 1);
    }
  }

  static std::map<std::string, Tensor> ReadWeights(const Json& model, const std::string& json_path,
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

  // A tensor of the network: the layer and output that produce it; `vector` marks 1 × 1 maps
  // (squeeze-and-excite branches), which multiply feature maps channel-wise.
  struct Port {
    int layer = 0, output = 0;
    bool vector = false;
  };

  void Build(const std::map<std::string, const Json*>& nodes,
             const std::map<std::string, Tensor>& weights, const std::string& path) {
    std::map<std::string, Port> ports;
    auto strip = [](std::string s) {
      if (!s.empty() && s[0] == '^') s.erase(0, 1);
      return s.substr(0, s.find(':'));
    };
    auto node = [&](const std::string& name) -> const Json& {
      auto it = nodes.find(name);
      if (it == nodes.end()) Fail(path, ": graph has no node '", name, "'");
      return *it->second;
    };
    auto weight = [&](const std::string& name) -> const Tensor& {
      auto it = weights.find(name);
      if (it == weights.end()) Fail(path, ": no weights for '", name, "'");
      return it->second;
    };
    auto is_const = [&](const std::string& name) { return node(name)["op"] == "Const"; };
    int counter = 0;
    auto add = [&](const std::string& type, cv::dnn::LayerParams lp, std::vector<Port> inputs,
                   bool vector) {
      lp.type = type;
      lp.name = "l" + std::to_string(counter++) + "_" + type;
      const int id = net.addLayer(lp.name, type, lp);
      for (size_t k = 0; k < inputs.size(); ++k) {
        net.connect(inputs[k].layer, inputs[k].output, id, static_cast<int>(k));
      }
      return Port{id, 0, vector};
    };
    std::function<Port(const std::string&)> make = [&](const std::string& raw) -> Port {
      const std::string name = strip(raw);
      if (auto it = ports.find(name); it != ports.end()) return it->second;
      const Json& n = node(name);
      const std::string op = n["op"].get<std::string>();
      std::vector<std::string> in;
      for (const auto& i : n.value("input", Json::array()))
        in.push_back(strip(i.get<std::string>()));
      Port port;
      if (op == "Placeholder") {
        net.setInputsNames({"images"});
        port = Port{0, 0, false};
      } else if (op == "Identity") {
        port = make(in.at(0));
      } else if (op == "_FusedConv2D" || op == "FusedDepthwiseConv2dNative" || op == "Conv2D" ||
                 op == "DepthwiseConv2dNative") {
        const Port x = make(in.at(0));
        const Tensor& w = weight(in.at(1));
        const bool depthwise = op.find("Depthwise") != std::string::npos;
        const int kh = w.shape.at(0), kw = w.shape.at(1), ci = w.shape.at(2), co = w.shape.at(3);
        const int out_channels = depthwise ? ci * co : co;
        cv::dnn::LayerParams lp;
        lp.set("kernel_h", kh);
        lp.set("kernel_w", kw);
        const std::vector<int> strides = IntList(n, "strides");
        lp.set("stride_h", strides.size() == 4 ? strides[1] : 1);
        lp.set("stride_w", strides.size() == 4 ? strides[2] : 1);
        lp.set("pad_mode", Attr(n, "padding"));  // TensorFlow's SAME / VALID
        lp.set("num_output", out_channels);
        lp.set("group", depthwise ? ci : 1);
        const int in_per_group = depthwise ? 1 : ci;
        const int sz[] = {out_channels, in_per_group, kh, kw};
        cv::Mat blob(4, sz, CV_32F);
        float* b = blob.ptr<float>();
        for (int y = 0; y < kh; ++y) {
          for (int xx = 0; xx < kw; ++xx) {
            for (int c = 0; c < ci; ++c) {
              for (int o = 0; o < co; ++o) {
                const float v = w.values[((static_cast<size_t>(y) * kw + xx) * ci + c) * co + o];
                const int oc = depthwise ? c * co + o : o, ic = depthwise ? 0 : c;
                b[((static_cast<size_t>(oc) * in_per_group + ic) * kh + y) * kw + xx] = v;
              }
            }
          }
        }
        lp.blobs.push_back(blob);
        const std::vector<std::string> fused = FusedOps(n);
        const bool bias = std::find(fused.begin(), fused.end(), "BiasAdd") != fused.end();
        lp.set("bias_term", bias);
        if (bias) {
          const Tensor& bt = weight(in.at(2));
          cv::Mat bm(1, out_channels, CV_32F);
          std::copy(bt.values.begin(), bt.values.end(), bm.ptr<float>());
          lp.blobs.push_back(bm);
        }
        port = add("Convolution", lp, {x}, x.vector);
        for (const std::string& f : fused) {
          if (f == "Relu") port = add("ReLU", {}, {port}, port.vector);
          if (f == "Relu6") {
            cv::dnn::LayerParams r;
            r.set("min_value", 0.0f);
            r.set("max_value", 6.0f);
            port = add("ReLU6", r, {port}, port.vector);
          }
          if (f != "BiasAdd" && f != "Relu" && f != "Relu6") {
            Fail(path, ": node '", name, "': fused op ", f, " not supported");
          }
        }
      } else if (op == "Relu" || op == "Sigmoid") {
        const Port x = make(in.at(0));
        port = add(op == "Relu" ? "ReLU" : "Sigmoid", {}, {x}, x.vector);
      } else if (op == "Relu6") {
        const Port x = make(in.at(0));
        cv::dnn::LayerParams r;
        r.set("min_value", 0.0f);
        r.set("max_value", 6.0f);
        port = add("ReLU6", r, {x}, x.vector);
      } else if (op == "Add" || op == "Mul") {
        const bool c0 = is_const(in.at(0)), c1 = is_const(in.at(1));
        if (c0 || c1) {
          const Tensor& k = weight(c0 ? in[0] : in[1]);
          if (k.values.size() != 1) Fail(path, ": node '", name, "': only scalar constants");
          const Port x = make(c0 ? in[1] : in[0]);
          cv::dnn::LayerParams lp;  // Power: (shift + scale · x)^1
          lp.set("power", 1.0f);
          lp.set("scale", op == "Mul" ? k.values[0] : 1.0f);
          lp.set("shift", op == "Add" ? k.values[0] : 0.0f);
          port = add("Power", lp, {x}, x.vector);
        } else {
          const Port a = make(in[0]), b = make(in[1]);
          if (op == "Mul" && a.vector != b.vector) {
            // Feature map × per-channel vector: Scale with the vector as second input.
            const Port map = a.vector ? b : a, vec = a.vector ? a : b;
            cv::dnn::LayerParams lp;
            lp.set("axis", 1);
            lp.set("bias_term", false);
            port = add("Scale", lp, {map, vec}, false);
          } else {
            cv::dnn::LayerParams lp;
            lp.set("operation", op == "Add" ? "sum" : "prod");
            port = add("Eltwise", lp, {a, b}, a.vector && b.vector);
          }
        }
      } else if (op == "Mean") {
        const Port x = make(in.at(0));
        cv::dnn::LayerParams lp;
        lp.set("pool", "ave");
        lp.set("global_pooling", true);
        port = add("Pooling", lp, {x}, true);
      } else if (op == "ResizeBilinear") {
        const Port x = make(in.at(0));
        const Tensor& size = weight(in.at(1));
        cv::dnn::LayerParams lp;
        lp.set("interpolation", "bilinear");
        lp.set("height", static_cast<int>(size.values.at(0)));
        lp.set("width", static_cast<int>(size.values.at(1)));
        lp.set("align_corners", false);
        lp.set("half_pixel_centers", false);
        port = add("Resize", lp, {x}, false);
      } else if (op == "ConcatV2") {
        std::vector<Port> xs;
        for (size_t k = 0; k + 1 < in.size(); ++k) xs.push_back(make(in[k]));
        const Tensor& axis = weight(in.back());
        if (axis.values.at(0) != 3 && axis.values.at(0) != -1) {
          Fail(path, ": node '", name, "': concat only over channels");
        }
        cv::dnn::LayerParams lp;
        lp.set("axis", 1);  // NHWC channels → NCHW
        port = add("Concat", lp, xs, false);
      } else {
        Fail(path, ": node '", name, "': op ", op, " not supported");
      }
      ports[name] = port;
      return port;
    };
    const Port heat = make(kHeatmap), box = make(kBoxes);
    heat_layer = net.getLayerNames()[heat.layer - 1];
    box_layer = net.getLayerNames()[box.layer - 1];
    net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
  }
};

CenterNet::CenterNet(const std::string& model_dir) : impl_(std::make_unique<Impl>()) {
  impl_->Load(model_dir);
}

CenterNet::~CenterNet() = default;

std::vector<Detection> CenterNet::Detect(const Image8& bgr, double min_score,
                                         int max_detections) const {
  SG3D_CHECK(bgr.channels == 3 && bgr.width > 0 && bgr.height > 0);
  const cv::Mat img(bgr.height, bgr.width, CV_8UC3, const_cast<uint8_t*>(bgr.data.data()));
  const cv::Mat blob = cv::dnn::blobFromImage(img, 1.0, cv::Size(kInput, kInput), cv::Scalar(),
                                              /*swapRB=*/true, /*crop=*/false, CV_32F);
  std::vector<cv::Mat> outs;
  {
    std::lock_guard<std::mutex> lock(impl_->mutex);
    impl_->net.setInput(blob);
    impl_->net.forward(outs, std::vector<cv::String>{impl_->heat_layer, impl_->box_layer});
  }
  const cv::Mat& heat = outs[0];  // 1 × 80 × 128 × 128
  const cv::Mat& wh = outs[1];    // 1 × 4 × 128 × 128: left, top, right, bottom (input px)
  const int classes = heat.size[1], gh = heat.size[2], gw = heat.size[3];
  const float* hp = heat.ptr<float>();
  const float* bp = wh.ptr<float>();
  const double sx = static_cast<double>(bgr.width) / kInput,
               sy = static_cast<double>(bgr.height) / kInput;
  const int stride = kInput / gw;
  std::vector<Detection> out;
  for (int c = 0; c < classes; ++c) {
    const float* h = hp + static_cast<size_t>(c) * gh * gw;
    for (int y = 0; y < gh; ++y) {
      for (int x = 0; x < gw; ++x) {
        const float v = h[y * gw + x];
        if (v < min_score) continue;
        bool peak = true;  // 3 × 3 local maximum
        for (int dy = -1; dy <= 1 && peak; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            const int yy = y + dy, xx = x + dx;
            if ((dy || dx) && yy >= 0 && yy < gh && xx >= 0 && xx < gw && h[yy * gw + xx] > v) {
              peak = false;
              break;
            }
          }
        }
        if (!peak) continue;
        const size_t k = static_cast<size_t>(y) * gw + x, plane = static_cast<size_t>(gh) * gw;
        const double l = bp[k], t = bp[plane + k], r = bp[2 * plane + k], b = bp[3 * plane + k];
        double x0 = (stride * x - l) * sx, y0 = (stride * y - t) * sy;
        double x1 = (stride * x + r) * sx, y1 = (stride * y + b) * sy;
        x0 = std::clamp(x0, 0.0, double(bgr.width));
        x1 = std::clamp(x1, 0.0, double(bgr.width));
        y0 = std::clamp(y0, 0.0, double(bgr.height));
        y1 = std::clamp(y1, 0.0, double(bgr.height));
        if (x1 - x0 < 1 || y1 - y0 < 1) continue;
        Detection d;
        d.cls = impl_->labels[c];
        d.score = v;
        d.bbox_x = x0;
        d.bbox_y = y0;
        d.bbox_w = x1 - x0;
        d.bbox_h = y1 - y0;
        out.push_back(d);
      }
    }
  }
  std::sort(out.begin(), out.end(),
            [](const Detection& a, const Detection& b) { return a.score > b.score; });
  if (static_cast<int>(out.size()) > max_detections) out.resize(max_detections);
  return out;
}

}  // namespace sg3d
