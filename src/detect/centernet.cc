#include "detect/centernet.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <mutex>
#include <opencv2/core.hpp>
#include <opencv2/dnn.hpp>
#include <opencv2/dnn/shape_utils.hpp>
#include <opencv2/imgproc.hpp>
#include <regex>
#include <sstream>

#include "detect/centernet_xnnpack.h"
#include "detect/tfjs_graph.h"
#include "framing/image_io.h"
#include "util/error.h"
#include "util/progress.h"

namespace sg3d {

std::string DefaultCenterNetDir() {
  if (const char* d = std::getenv("SG3D_MODEL_DIR"); d && *d) return d;
  const char* home = std::getenv("HOME");
  return std::string(home ? home : ".") + "/.cache/sg3d/centernet";
}

namespace {

constexpr int kInput = 512;  // the graph's input is 1 × 512 × 512 × 3, RGB 0…255 (OpenCV)
constexpr const char* kHeatmap = "tower_0/keypoints";
constexpr const char* kBoxes = "tower_0/wh";

// The network's two outputs: `heat`, the class scores, and `wh`, the box sides (left, top,
// right, bottom, in input pixels), on a grid of gh × gw cells; value (c, y, x) is at
// c · channel_stride + (y · gw + x) · pixel_stride, with each map's strides (NCHW from OpenCV,
// NHWC from XNNPACK).
struct HeadOutput {
  const float* heat = nullptr;
  const float* wh = nullptr;
  int classes = 0, gh = 0, gw = 0;
  size_t channel_stride = 0, pixel_stride = 0;  // of heat
  size_t wh_channel_stride = 0, wh_pixel_stride = 0;
};

// Heatmap peaks as boxes in the image's pixels, for an input of input × input pixels.
std::vector<Detection> Decode(const HeadOutput& o, int input, const Image8& bgr,
                              const std::vector<std::string>& labels, double min_score,
                              int max_detections) {
  const int gh = o.gh, gw = o.gw;
  const size_t cs = o.channel_stride, ps = o.pixel_stride;
  const float* hp = o.heat;
  const float* bp = o.wh;
  const double sx = static_cast<double>(bgr.width) / input,
               sy = static_cast<double>(bgr.height) / input;
  const int stride = input / gw;
  std::vector<Detection> out;
  for (int c = 0; c < o.classes; ++c) {
    const float* h = hp + c * cs;
    auto at = [&](int y, int x) { return h[(static_cast<size_t>(y) * gw + x) * ps]; };
    for (int y = 0; y < gh; ++y) {
      for (int x = 0; x < gw; ++x) {
        const float v = at(y, x);
        if (v < min_score) continue;
        bool peak = true;  // 3 × 3 local maximum
        for (int dy = -1; dy <= 1 && peak; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            const int yy = y + dy, xx = x + dx;
            if ((dy || dx) && yy >= 0 && yy < gh && xx >= 0 && xx < gw && at(yy, xx) > v) {
              peak = false;
              break;
            }
          }
        }
        if (!peak) continue;
        const float* b = bp + (static_cast<size_t>(y) * gw + x) * o.wh_pixel_stride;
        const size_t bs = o.wh_channel_stride;
        const double l = b[0], t = b[bs], r = b[2 * bs], bo = b[3 * bs];
        double x0 = (stride * x - l) * sx, y0 = (stride * y - t) * sy;
        double x1 = (stride * x + r) * sx, y1 = (stride * y + bo) * sy;
        x0 = std::clamp(x0, 0.0, double(bgr.width));
        x1 = std::clamp(x1, 0.0, double(bgr.width));
        y0 = std::clamp(y0, 0.0, double(bgr.height));
        y1 = std::clamp(y1, 0.0, double(bgr.height));
        if (x1 - x0 < 1 || y1 - y0 < 1) continue;
        Detection d;
        d.cls = labels[c];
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

// Multiply-adds of one layer for a given network input. Convolutions are counted from their
// weights (output pixels × output channels × input channels per group × kernel area): OpenCV's
// getFLOPS ignores groups and so counts a depthwise convolution as a full one. Any other layer
// counts one per output value.
double MultiplyAdds(cv::dnn::Net& net, int id, const cv::dnn::MatShape& input) {
  std::vector<cv::dnn::MatShape> in, out;
  net.getLayerShapes(input, id, in, out);
  if (out.empty()) return 0;
  const double outputs = static_cast<double>(cv::dnn::total(out[0]));
  const cv::Ptr<cv::dnn::Layer> layer = net.getLayer(id);
  if (layer->type == "Convolution" && !layer->blobs.empty()) {
    const cv::Mat& w = layer->blobs[0];  // out channels × in channels per group × kh × kw
    return outputs * w.size[1] * w.size[2] * w.size[3];
  }
  return outputs;
}

}  // namespace

CenterNetRuntime ParseCenterNetRuntime(const std::string& name) {
  if (name == "xnnpack") return CenterNetRuntime::kXnnpack;
  if (name == "opencv") return CenterNetRuntime::kOpenCv;
  Fail("--centernet-runtime: unknown runtime '", name, "' (expected xnnpack or opencv)");
}

const char* CenterNetRuntimeName(CenterNetRuntime runtime) {
  return runtime == CenterNetRuntime::kXnnpack ? "xnnpack" : "opencv";
}

void CheckCenterNetInput(CenterNetRuntime runtime, int input) {
  if (input < 128 || input > 1024 || input % 32 != 0) {
    Fail("--centernet-input: must be a multiple of 32 in 128…1024, got ", input);
  }
  if (input != kInput && runtime != CenterNetRuntime::kXnnpack) {
    Fail("--centernet-input: only the xnnpack runtime runs other input sizes than ", kInput);
  }
}

namespace {

// OpenCV's Convolution layer of a lowered conv (tfjs_graph.h): TensorFlow's HWIO filter
// (depthwise: H W C multiplier) as OIHW with one group per input channel for depthwise.
cv::dnn::LayerParams ConvolutionParams(const tfjs::Op& op) {
  const tfjs::Tensor& w = *op.filter;
  const int kh = w.shape.at(0), kw = w.shape.at(1), ci = w.shape.at(2), co = w.shape.at(3);
  const int out_channels = op.depthwise ? ci * co : co;
  cv::dnn::LayerParams lp;
  lp.set("kernel_h", kh);
  lp.set("kernel_w", kw);
  lp.set("stride_h", op.stride_h);
  lp.set("stride_w", op.stride_w);
  lp.set("pad_mode", op.same_padding ? "SAME" : "VALID");  // TensorFlow's padding
  lp.set("num_output", out_channels);
  lp.set("group", op.depthwise ? ci : 1);
  const int in_per_group = op.depthwise ? 1 : ci;
  const int sz[] = {out_channels, in_per_group, kh, kw};
  cv::Mat blob(4, sz, CV_32F);
  float* b = blob.ptr<float>();
  for (int y = 0; y < kh; ++y) {
    for (int xx = 0; xx < kw; ++xx) {
      for (int c = 0; c < ci; ++c) {
        for (int o = 0; o < co; ++o) {
          const float v = w.values[((static_cast<size_t>(y) * kw + xx) * ci + c) * co + o];
          const int oc = op.depthwise ? c * co + o : o, ic = op.depthwise ? 0 : c;
          b[((static_cast<size_t>(oc) * in_per_group + ic) * kh + y) * kw + xx] = v;
        }
      }
    }
  }
  lp.blobs.push_back(blob);
  lp.set("bias_term", op.bias != nullptr);
  if (op.bias) {
    cv::Mat bm(1, out_channels, CV_32F);
    std::copy(op.bias->values.begin(), op.bias->values.end(), bm.ptr<float>());
    lp.blobs.push_back(bm);
  }
  return lp;
}

}  // namespace

struct CenterNet::Impl {
  CenterNetRuntime runtime = CenterNetRuntime::kXnnpack;
  int input = kInput;  // XNNPACK: the side of the square input
  // XNNPACK: runtimes not in use, each with its input buffer (512 × 512 × 3 RGB floats).
  struct Slot {
    std::unique_ptr<XnnNetwork> net;
    std::vector<float> input;
  };
  std::vector<std::unique_ptr<Slot>> idle;
  // OpenCV: built at load for the OpenCV runtime, on first need (Cost) for XNNPACK.
  bool opencv_built = false;
  cv::dnn::Net net;
  std::unique_ptr<tfjs::Graph> graph;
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
    graph = std::make_unique<tfjs::Graph>(json_path, bin_path);
    if (runtime == CenterNetRuntime::kOpenCv) {
      BuildOpenCv(*graph);
    } else {
      idle.push_back(NewSlot());  // one now, so a graph XNNPACK cannot run fails at load
    }
  }

  std::unique_ptr<Slot> NewSlot() const {
    auto slot = std::make_unique<Slot>();
    slot->net = std::make_unique<XnnNetwork>(*graph, kHeatmap, kBoxes, input);
    slot->input.resize(static_cast<size_t>(input) * input * 3 + XnnNetwork::kInputPadding);
    return slot;
  }

  std::unique_ptr<Slot> Acquire() {
    {
      std::lock_guard<std::mutex> lock(mutex);
      if (!idle.empty()) {
        std::unique_ptr<Slot> s = std::move(idle.back());
        idle.pop_back();
        return s;
      }
    }
    return NewSlot();  // another caller at the same time: a runtime of its own
  }

  void Release(std::unique_ptr<Slot> slot) {
    std::lock_guard<std::mutex> lock(mutex);
    idle.push_back(std::move(slot));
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

  // A tensor of the network: the layer and output that produce it; `vector` marks 1 × 1 maps
  // (squeeze-and-excite branches), which multiply feature maps channel-wise.
  struct Port {
    int layer = 0, output = 0;
    bool vector = false;
  };

  void BuildOpenCv(const tfjs::Graph& g) {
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
    // x · k, as a Power layer: (shift + scale · x)^1; nothing for k = 1.
    auto scale = [&](Port x, float k) {
      if (k == 1.0f) return x;
      cv::dnn::LayerParams lp;
      lp.set("power", 1.0f);
      lp.set("scale", k);
      lp.set("shift", 0.0f);
      return add("Power", lp, {x}, x.vector);
    };
    auto relu6 = [&](Port x) {
      cv::dnn::LayerParams r;
      r.set("min_value", 0.0f);
      r.set("max_value", 6.0f);
      return add("ReLU6", r, {x}, x.vector);
    };
    const tfjs::Lowered lowered = tfjs::Lower(g, {kHeatmap, kBoxes});
    std::vector<Port> ports;  // per op
    using Kind = tfjs::Op::Kind;
    for (const tfjs::Op& op : lowered.ops) {
      auto in = [&](size_t k) { return ports.at(op.inputs.at(k)); };
      Port port;
      switch (op.kind) {
        case Kind::kInput:
          net.setInputsNames({"images"});
          port = Port{0, 0, false};
          break;
        case Kind::kConv: {
          const Port x = in(0);
          cv::dnn::LayerParams lp = ConvolutionParams(op);
          port = add("Convolution", lp, {x}, x.vector);
          if (op.activation == tfjs::Op::Activation::kRelu) port = add("ReLU", {}, {port}, port.vector);
          if (op.activation == tfjs::Op::Activation::kRelu6) port = relu6(port);
          break;
        }
        case Kind::kRelu:
        case Kind::kSigmoid: {
          const Port x = in(0);
          port = add(op.kind == Kind::kRelu ? "ReLU" : "Sigmoid", {}, {x}, x.vector);
          break;
        }
        case Kind::kRelu6:
          port = relu6(in(0));
          break;
        case Kind::kHardSwish: {
          const Port x = in(0);
          port = scale(add("HardSwish", {}, {x}, x.vector), 6 * op.c);
          break;
        }
        case Kind::kHardSigmoid: {
          const Port x = in(0);
          cv::dnn::LayerParams lp;  // max(0, min(1, alpha · x + beta))
          lp.set("alpha", 1.0f / 6);
          lp.set("beta", 0.5f);
          port = scale(add("HardSigmoid", lp, {x}, x.vector), 6 * op.c);
          break;
        }
        case Kind::kAdd:
        case Kind::kMul: {
          const bool mul = op.kind == Kind::kMul;
          if (op.scalar) {
            const Port x = in(0);
            cv::dnn::LayerParams lp;  // Power: (shift + scale · x)^1
            lp.set("power", 1.0f);
            lp.set("scale", mul ? *op.scalar : 1.0f);
            lp.set("shift", mul ? 0.0f : *op.scalar);
            port = add("Power", lp, {x}, x.vector);
            break;
          }
          const Port a = in(0), b = in(1);
          if (mul && a.vector != b.vector) {
            // Feature map × per-channel vector: Scale with the vector as second input.
            const Port map = a.vector ? b : a, vec = a.vector ? a : b;
            cv::dnn::LayerParams lp;
            lp.set("axis", 1);
            lp.set("bias_term", false);
            port = add("Scale", lp, {map, vec}, false);
          } else {
            cv::dnn::LayerParams lp;
            lp.set("operation", mul ? "prod" : "sum");
            port = add("Eltwise", lp, {a, b}, a.vector && b.vector);
          }
          break;
        }
        case Kind::kMean: {
          cv::dnn::LayerParams lp;
          lp.set("pool", "ave");
          lp.set("global_pooling", true);
          port = add("Pooling", lp, {in(0)}, true);
          break;
        }
        case Kind::kResize: {
          cv::dnn::LayerParams lp;
          lp.set("interpolation", "bilinear");
          lp.set("height", op.height);
          lp.set("width", op.width);
          lp.set("align_corners", false);
          lp.set("half_pixel_centers", op.half_pixel_centers);
          port = add("Resize", lp, {in(0)}, false);
          break;
        }
        case Kind::kConcat: {
          std::vector<Port> xs;
          for (size_t k = 0; k < op.inputs.size(); ++k) xs.push_back(in(k));
          cv::dnn::LayerParams lp;
          lp.set("axis", 1);  // NHWC channels → NCHW
          port = add("Concat", lp, xs, false);
          break;
        }
      }
      ports.push_back(port);
    }
    const Port heat = ports[lowered.outputs[0]], box = ports[lowered.outputs[1]];
    heat_layer = net.getLayerNames()[heat.layer - 1];
    box_layer = net.getLayerNames()[box.layer - 1];
    net.setPreferableBackend(cv::dnn::DNN_BACKEND_OPENCV);
    net.setPreferableTarget(cv::dnn::DNN_TARGET_CPU);
    opencv_built = true;
  }
};

CenterNet::CenterNet(const std::string& model_dir, CenterNetRuntime runtime, int input)
    : impl_(std::make_unique<Impl>()) {
  CheckCenterNetInput(runtime, input);
  impl_->runtime = runtime;
  impl_->input = input;
  impl_->Load(model_dir);
}

CenterNet::~CenterNet() = default;

std::vector<Detection> CenterNet::Detect(const Image8& bgr, double min_score,
                                         int max_detections) const {
  SG3D_CHECK(bgr.channels == 3 && bgr.width > 0 && bgr.height > 0);
  const cv::Mat image(bgr.height, bgr.width, CV_8UC3, const_cast<uint8_t*>(bgr.data.data()));
  HeadOutput o;
  if (impl_->runtime == CenterNetRuntime::kXnnpack) {
    std::unique_ptr<Impl::Slot> slot = impl_->Acquire();
    XnnNetwork& net = *slot->net;
    // As blobFromImage: a bilinear resize to the input, BGR → RGB, 0…255 floats; NHWC.
    cv::Mat resized, rgb;
    const int in = impl_->input;
    cv::resize(image, resized, cv::Size(in, in), 0, 0, cv::INTER_LINEAR);
    cv::cvtColor(resized, rgb, cv::COLOR_BGR2RGB);
    cv::Mat input(in, in, CV_32FC3, slot->input.data());
    rgb.convertTo(input, CV_32F);
    net.Run(slot->input.data());
    o.heat = net.heat();
    o.wh = net.boxes();
    o.classes = net.classes();
    o.gh = net.grid_h();
    o.gw = net.grid_w();
    o.channel_stride = 1;  // NHWC
    o.pixel_stride = o.classes;
    o.wh_channel_stride = 1;
    o.wh_pixel_stride = 4;
    std::vector<Detection> out = Decode(o, in, bgr, impl_->labels, min_score, max_detections);
    impl_->Release(std::move(slot));
    return out;
  }
  const cv::Mat blob = cv::dnn::blobFromImage(image, 1.0, cv::Size(kInput, kInput), cv::Scalar(),
                                              /*swapRB=*/true, /*crop=*/false, CV_32F);
  std::vector<cv::Mat> outs;
  std::lock_guard<std::mutex> lock(impl_->mutex);  // one pass at a time, and its outputs
  impl_->net.setInput(blob);
  impl_->net.forward(outs, std::vector<cv::String>{impl_->heat_layer, impl_->box_layer});
  o.heat = outs[0].ptr<float>();
  o.wh = outs[1].ptr<float>();
  o.classes = outs[0].size[1];
  o.gh = outs[0].size[2];
  o.gw = outs[0].size[3];
  o.channel_stride = static_cast<size_t>(o.gh) * o.gw;  // NCHW
  o.pixel_stride = 1;
  o.wh_channel_stride = o.channel_stride;
  o.wh_pixel_stride = 1;
  return Decode(o, kInput, bgr, impl_->labels, min_score, max_detections);
}

std::vector<CenterNet::LayerCost> CenterNet::Cost() const {
  std::lock_guard<std::mutex> lock(impl_->mutex);
  if (!impl_->opencv_built) {  // built and run once on a blank image, so that shapes are set
    impl_->BuildOpenCv(*impl_->graph);
    const int size[] = {1, 3, kInput, kInput};
    impl_->net.setInput(cv::Mat(4, size, CV_32F, cv::Scalar(0)));
    impl_->net.forward(impl_->heat_layer);
  }
  cv::dnn::Net& net = impl_->net;
  const cv::dnn::MatShape input{1, 3, kInput, kInput};
  std::vector<double> timings;
  net.getPerfProfile(timings);
  const std::vector<cv::String> names = net.getLayerNames();
  std::map<std::string, LayerCost> by_type;
  const double tick_ms = 1000.0 / cv::getTickFrequency();
  for (size_t i = 0; i < names.size(); ++i) {
    const int id = net.getLayerId(names[i]);
    const cv::Ptr<cv::dnn::Layer> layer = net.getLayer(id);
    std::string type = layer->type;
    if (type == "Convolution" && !layer->blobs.empty()) {  // by kind: where the time goes
      const cv::Mat& w = layer->blobs[0];
      type += w.size[1] == 1 ? " depthwise" : w.size[2] == 1 ? " 1x1" : " 3x3";
    }
    LayerCost& c = by_type[type];
    c.type = type;
    ++c.layers;
    c.mult_adds += MultiplyAdds(net, id, input);
    if (i < timings.size()) c.ms += timings[i] * tick_ms;
  }
  std::vector<LayerCost> out;
  for (auto& [type, c] : by_type) out.push_back(c);
  std::sort(out.begin(), out.end(),
            [](const LayerCost& a, const LayerCost& b) { return a.mult_adds > b.mult_adds; });
  return out;
}

std::vector<std::vector<Detection>> DetectImages(const CenterNet& net,
                                                 const std::vector<std::string>& paths,
                                                 double min_score) {
  std::vector<std::vector<Detection>> found(paths.size());
  Progress progress("detect", "images", paths.size());
  tbb::parallel_for(size_t{0}, paths.size(), [&](size_t i) {
    Image8 img;
    ReadColorImage(paths[i], &img);
    found[i] = net.Detect(img, min_score);
    progress.Add();
  });
  return found;
}

}  // namespace sg3d
