#include "detect/centernet_xnnpack.h"

#include <xnnpack.h>

#include <cmath>
#include <deque>
#include <functional>
#include <limits>
#include <map>
#include <mutex>
#include <vector>

#include "detect/tfjs_graph.h"
#include "util/error.h"

namespace sg3d {
namespace {

static_assert(XnnNetwork::kInputPadding * sizeof(float) >= XNN_EXTRA_BYTES);

constexpr uint32_t kInputId = 0, kHeatId = 1, kBoxesId = 2;  // the external values

void Check(xnn_status status, const std::string& what) {
  if (status != xnn_status_success) {
    Fail("XNNPACK: ", what, " failed (status ", static_cast<int>(status), ")");
  }
}

void InitializeOnce() {
  static std::once_flag once;
  std::call_once(once, [] { Check(xnn_initialize(nullptr), "initialisation"); });
}

// A tensor of the subgraph and its NHWC shape.
struct Value {
  uint32_t id = 0;
  std::vector<size_t> dims;
};

}  // namespace

struct XnnNetwork::Impl {
  xnn_subgraph_t subgraph = nullptr;
  xnn_runtime_t runtime = nullptr;
  std::deque<std::vector<float>> statics;  // filters, biases, constants: outlive the runtime
  std::vector<float> heat, boxes;
  int classes = 0, grid_h = 0, grid_w = 0;
  const float* bound_input = nullptr;

  ~Impl() {
    if (runtime) xnn_delete_runtime(runtime);
    if (subgraph) xnn_delete_subgraph(subgraph);
  }

  uint32_t Define(const std::vector<size_t>& dims, const float* data = nullptr,
                  uint32_t external = XNN_INVALID_VALUE_ID, uint32_t flags = 0) {
    uint32_t id = 0;
    Check(xnn_define_tensor_value(subgraph, xnn_datatype_fp32, dims.size(), dims.data(), data,
                                  external, flags, &id),
          "tensor definition");
    return id;
  }
  uint32_t Static(std::vector<float> values, const std::vector<size_t>& dims) {
    statics.push_back(std::move(values));
    return Define(dims, statics.back().data());
  }

  void Build(const tfjs::Graph& g, const std::string& heat_name, const std::string& boxes_name,
             int input, int batch) {
    Check(xnn_create_subgraph(3, 0, &subgraph), "subgraph creation");
    std::map<std::string, Value> values;
    const float inf = std::numeric_limits<float>::infinity();
    std::function<Value(const std::string&)> make = [&](const std::string& name) -> Value {
      if (auto it = values.find(name); it != values.end()) return it->second;
      const tfjs::Json& n = g.Node(name);
      const std::string op = n["op"].get<std::string>();
      const std::vector<std::string> in = g.Inputs(n);
      auto unsupported = [&](const std::string& why) {
        Fail(g.path(), ": node '", name, "' (", op, "): ", why, " not supported");
      };
      Value v;
      if (op == "Placeholder") {
        v.dims = {size_t(batch), size_t(input), size_t(input), 3};
        v.id = Define(v.dims, nullptr, kInputId, XNN_VALUE_FLAG_EXTERNAL_INPUT);
      } else if (op == "Identity") {
        v = make(in.at(0));
      } else if (op == "_FusedConv2D" || op == "FusedDepthwiseConv2dNative" || op == "Conv2D" ||
                 op == "DepthwiseConv2dNative") {
        const Value x = make(in.at(0));
        const tfjs::Tensor& w = g.Weight(in.at(1));  // HWIO, or H W C multiplier
        const size_t kh = w.shape.at(0), kw = w.shape.at(1), ci = w.shape.at(2), co = w.shape.at(3);
        const bool depthwise = op.find("Depthwise") != std::string::npos;
        const size_t out_channels = depthwise ? ci * co : co;
        const std::vector<int> strides = tfjs::IntList(n, "strides");
        const size_t sh = strides.size() == 4 ? strides[1] : 1,
                     sw = strides.size() == 4 ? strides[2] : 1;
        for (int d : tfjs::IntList(n, "dilations")) {
          if (d != 1) unsupported("dilation");
        }
        const std::string padding = tfjs::Attr(n, "padding");
        if (padding != "SAME" && padding != "VALID") unsupported("padding " + padding);
        const bool same = padding == "SAME";
        float lo = -inf, hi = inf;
        bool bias = false;
        for (const std::string& f : tfjs::FusedOps(n)) {
          if (f == "BiasAdd") {
            bias = true;
          } else if (f == "Relu") {
            lo = 0;
          } else if (f == "Relu6") {
            lo = 0;
            hi = 6;
          } else {
            unsupported("fused op " + f);
          }
        }
        std::vector<float> filter(w.values.size());
        if (depthwise) {
          filter = w.values;  // [kh, kw, ci, multiplier] is [1, kh, kw, ci · multiplier]
        } else {
          for (size_t y = 0; y < kh; ++y) {
            for (size_t xx = 0; xx < kw; ++xx) {
              for (size_t c = 0; c < ci; ++c) {
                for (size_t o = 0; o < co; ++o) {
                  filter[((o * kh + y) * kw + xx) * ci + c] =
                      w.values[((y * kw + xx) * ci + c) * co + o];
                }
              }
            }
          }
        }
        std::vector<float> b(out_channels, 0.0f);
        if (bias) {
          const tfjs::Tensor& bt = g.Weight(in.at(2));
          if (bt.values.size() != out_channels) unsupported("bias size");
          b = bt.values;
        }
        const uint32_t fid = depthwise ? Static(std::move(filter), {1, kh, kw, out_channels})
                                       : Static(std::move(filter), {co, kh, kw, ci});
        const uint32_t bid = Static(std::move(b), {out_channels});
        const size_t ih = x.dims[1], iw = x.dims[2];
        const size_t oh = same ? (ih + sh - 1) / sh : (ih - kh) / sh + 1;
        const size_t ow = same ? (iw + sw - 1) / sw : (iw - kw) / sw + 1;
        v.dims = {x.dims[0], oh, ow, out_channels};
        v.id = Define(v.dims);
        const uint32_t flags = same ? XNN_FLAG_TENSORFLOW_SAME_PADDING : 0;
        if (depthwise) {
          Check(xnn_define_depthwise_convolution_2d(subgraph, 0, 0, 0, 0, kh, kw, sh, sw, 1, 1, co,
                                                    ci, lo, hi, x.id, fid, bid, v.id, flags),
                name);
        } else {
          Check(xnn_define_convolution_2d(subgraph, 0, 0, 0, 0, kh, kw, sh, sw, 1, 1, 1, ci, co, lo,
                                          hi, x.id, fid, bid, v.id, flags),
                name);
        }
      } else if (const auto hs = g.HardSwish(n)) {
        const Value x = make(hs->input);
        v.dims = x.dims;
        v.id = Define(v.dims);
        Check(xnn_define_hardswish(subgraph, x.id, v.id, 0), name);
        if (6 * hs->c != 1.0f) {  // the graph's c is not quite 1/6 (tfjs_graph.h)
          const uint32_t k = Static({6 * hs->c}, {1}), scaled = Define(v.dims);
          Check(xnn_define_multiply2(subgraph, -inf, inf, v.id, k, scaled, 0), name);
          v.id = scaled;
        }
      } else if (const auto hg = g.HardSigmoid(n)) {
        // relu6(x + 3) · c: an add clamped to [0, 6], then a multiply.
        const Value x = make(hg->input);
        const uint32_t three = Static({3.0f}, {1}), c = Static({hg->c}, {1});
        const uint32_t t = Define(x.dims);
        Check(xnn_define_add2(subgraph, 0.0f, 6.0f, x.id, three, t, 0), name);
        v.dims = x.dims;
        v.id = Define(v.dims);
        Check(xnn_define_multiply2(subgraph, -inf, inf, t, c, v.id, 0), name);
      } else if (op == "Relu" || op == "Relu6") {
        const Value x = make(in.at(0));
        v.dims = x.dims;
        v.id = Define(v.dims);
        Check(xnn_define_clamp(subgraph, 0.0f, op == "Relu" ? inf : 6.0f, x.id, v.id, 0), name);
      } else if (op == "Sigmoid") {
        const Value x = make(in.at(0));
        v.dims = x.dims;
        v.id = Define(v.dims);
        Check(xnn_define_sigmoid(subgraph, x.id, v.id, 0), name);
      } else if (op == "Add" || op == "AddV2" || op == "Mul") {
        const bool c0 = g.IsConst(in.at(0)), c1 = g.IsConst(in.at(1));
        Value a, b;
        if (c0 || c1) {
          const tfjs::Tensor& k = g.Weight(c0 ? in[0] : in[1]);
          if (k.values.size() != 1) unsupported("a non-scalar constant");
          a = make(c0 ? in[1] : in[0]);
          b.id = Static({k.values[0]}, {1});
          b.dims = {1, 1, 1, 1};
        } else {
          a = make(in[0]);
          b = make(in[1]);
        }
        v.dims = a.dims;  // numpy broadcasting over equal ranks
        for (size_t d = 0; d < v.dims.size(); ++d) v.dims[d] = std::max(a.dims[d], b.dims[d]);
        v.id = Define(v.dims);
        Check(op == "Mul" ? xnn_define_multiply2(subgraph, -inf, inf, a.id, b.id, v.id, 0)
                          : xnn_define_add2(subgraph, -inf, inf, a.id, b.id, v.id, 0),
              name);
      } else if (op == "Mean") {
        const tfjs::Tensor& axes = g.Weight(in.at(1));
        if (axes.values != std::vector<float>{1, 2})
          unsupported("a mean over other axes than H, W");
        if (!n["attr"].contains("keep_dims") || !n["attr"]["keep_dims"].value("b", false)) {
          unsupported("a mean without keep_dims");
        }
        const Value x = make(in.at(0));
        v.dims = {x.dims[0], 1, 1, x.dims[3]};
        v.id = Define(v.dims);
        Check(xnn_define_global_average_pooling_2d(subgraph, -inf, inf, x.id, v.id, 0), name);
      } else if (op == "ResizeBilinear") {
        const Value x = make(in.at(0));
        const tfjs::Tensor& size = g.Weight(in.at(1));
        auto flag = [&](const char* key) {
          return n["attr"].contains(key) && n["attr"][key].value("b", false);
        };
        if (flag("align_corners")) unsupported("align_corners");
        // TensorFlow's legacy sampling (no half-pixel centres) unless the node asks for them.
        const uint32_t flags = flag("half_pixel_centers") ? 0 : XNN_FLAG_TENSORFLOW_LEGACY_MODE;
        // The sizes are constants for the graph's own input; they scale with ours.
        const size_t graph_input = g.InputSide();
        v.dims = {x.dims[0], size_t(size.values.at(0)) * input / graph_input,
                  size_t(size.values.at(1)) * input / graph_input, x.dims[3]};
        v.id = Define(v.dims);
        Check(
            xnn_define_static_resize_bilinear_2d(subgraph, v.dims[1], v.dims[2], x.id, v.id, flags),
            name);
      } else if (op == "ConcatV2") {
        // This XNNPACK has no concatenation: each input goes through a 1 × 1 convolution that
        // places its channels at their offset (weights 0 and 1, so exact), and the results are
        // added. About 3 % more multiply-adds than the network has.
        std::vector<Value> xs;
        for (size_t k = 0; k + 1 < in.size(); ++k) xs.push_back(make(in[k]));
        const tfjs::Tensor& axis = g.Weight(in.back());
        if (axis.values.at(0) != 3 && axis.values.at(0) != -1) unsupported("concat over space");
        size_t total = 0;
        for (const Value& x : xs) total += x.dims[3];
        v.dims = xs[0].dims;
        v.dims[3] = total;
        size_t offset = 0;
        uint32_t sum = XNN_INVALID_VALUE_ID;
        for (const Value& x : xs) {
          const size_t c = x.dims[3];
          std::vector<float> filter(total * c, 0.0f);  // OHWI: [total, 1, 1, c]
          for (size_t j = 0; j < c; ++j) filter[(offset + j) * c + j] = 1.0f;
          const uint32_t fid = Static(std::move(filter), {total, 1, 1, c});
          const uint32_t bid = Static(std::vector<float>(total, 0.0f), {total});
          const uint32_t placed = Define(v.dims);
          Check(xnn_define_convolution_2d(subgraph, 0, 0, 0, 0, 1, 1, 1, 1, 1, 1, 1, c, total, -inf,
                                          inf, x.id, fid, bid, placed, 0),
                name);
          if (sum == XNN_INVALID_VALUE_ID) {
            sum = placed;
          } else {
            const uint32_t next = Define(v.dims);
            Check(xnn_define_add2(subgraph, -inf, inf, sum, placed, next, 0), name);
            sum = next;
          }
          offset += c;
        }
        v.id = sum;
      } else {
        unsupported("the op");
      }
      values[name] = v;
      return v;
    };
    // The two outputs are copied into external values by identity clamps.
    const Value heat_v = make(heat_name), boxes_v = make(boxes_name);
    const float lo = -inf, hi = inf;
    const uint32_t heat_out = Define(heat_v.dims, nullptr, kHeatId, XNN_VALUE_FLAG_EXTERNAL_OUTPUT);
    const uint32_t boxes_out =
        Define(boxes_v.dims, nullptr, kBoxesId, XNN_VALUE_FLAG_EXTERNAL_OUTPUT);
    Check(xnn_define_clamp(subgraph, lo, hi, heat_v.id, heat_out, 0), heat_name);
    Check(xnn_define_clamp(subgraph, lo, hi, boxes_v.id, boxes_out, 0), boxes_name);
    if (boxes_v.dims[3] != 4 || heat_v.dims[1] != boxes_v.dims[1] ||
        heat_v.dims[2] != boxes_v.dims[2]) {
      Fail(g.path(), ": the heatmap and box outputs do not share a grid of 4-sided boxes");
    }
    classes = static_cast<int>(heat_v.dims[3]);
    grid_h = static_cast<int>(heat_v.dims[1]);
    grid_w = static_cast<int>(heat_v.dims[2]);
    heat.resize(batch * static_cast<size_t>(grid_h) * grid_w * classes + XNN_EXTRA_BYTES / 4);
    boxes.resize(batch * static_cast<size_t>(grid_h) * grid_w * 4 + XNN_EXTRA_BYTES / 4);
  }
};

XnnNetwork::XnnNetwork(const tfjs::Graph& graph, const std::string& heat, const std::string& boxes,
                       int input, int batch)
    : impl_(std::make_unique<Impl>()) {
  InitializeOnce();
  impl_->Build(graph, heat, boxes, input, batch);
  // No thread pool: a pass runs on the caller's thread; callers run side by side instead.
  Check(xnn_create_runtime_v2(impl_->subgraph, nullptr, 0, &impl_->runtime), "runtime creation");
}

XnnNetwork::~XnnNetwork() = default;

void XnnNetwork::Run(const float* input) {
  if (input != impl_->bound_input) {
    const xnn_external_value external[] = {{kInputId, const_cast<float*>(input)},
                                           {kHeatId, impl_->heat.data()},
                                           {kBoxesId, impl_->boxes.data()}};
    Check(xnn_setup_runtime(impl_->runtime, 3, external), "runtime setup");
    impl_->bound_input = input;
  }
  Check(xnn_invoke_runtime(impl_->runtime), "inference");
}

const float* XnnNetwork::heat() const { return impl_->heat.data(); }
const float* XnnNetwork::boxes() const { return impl_->boxes.data(); }
int XnnNetwork::classes() const { return impl_->classes; }
int XnnNetwork::grid_h() const { return impl_->grid_h; }
int XnnNetwork::grid_w() const { return impl_->grid_w; }

}  // namespace sg3d
