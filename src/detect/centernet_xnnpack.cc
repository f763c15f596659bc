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

  // The XNNPACK values of one lowered op (tfjs_graph.h), its inputs in `values`.
  Value DefineOp(const tfjs::Graph& g, const tfjs::Op& op, const std::vector<Value>& values,
                 int input, int batch) {
    using Kind = tfjs::Op::Kind;
    const float inf = std::numeric_limits<float>::infinity();
    auto in = [&](size_t k) { return values.at(op.inputs.at(k)); };
    const std::string& name = op.name;
    Value v;
    switch (op.kind) {
      case Kind::kInput:
        v.dims = {size_t(batch), size_t(input), size_t(input), 3};
        v.id = Define(v.dims, nullptr, kInputId, XNN_VALUE_FLAG_EXTERNAL_INPUT);
        break;
      case Kind::kConv: {
        const Value x = in(0);
        const tfjs::Tensor& w = *op.filter;  // HWIO, or H W C multiplier
        const size_t kh = w.shape.at(0), kw = w.shape.at(1), ci = w.shape.at(2), co = w.shape.at(3);
        const size_t out_channels = op.depthwise ? ci * co : co;
        const size_t sh = op.stride_h, sw = op.stride_w;
        const float lo = op.activation == tfjs::Op::Activation::kNone ? -inf : 0.0f;
        const float hi = op.activation == tfjs::Op::Activation::kRelu6 ? 6.0f : inf;
        std::vector<float> filter(w.values.size());
        if (op.depthwise) {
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
        std::vector<float> b = op.bias ? op.bias->values : std::vector<float>(out_channels, 0.0f);
        const uint32_t fid = op.depthwise ? Static(std::move(filter), {1, kh, kw, out_channels})
                                          : Static(std::move(filter), {co, kh, kw, ci});
        const uint32_t bid = Static(std::move(b), {out_channels});
        const size_t ih = x.dims[1], iw = x.dims[2];
        const bool same = op.same_padding;
        const size_t oh = same ? (ih + sh - 1) / sh : (ih - kh) / sh + 1;
        const size_t ow = same ? (iw + sw - 1) / sw : (iw - kw) / sw + 1;
        v.dims = {x.dims[0], oh, ow, out_channels};
        v.id = Define(v.dims);
        const uint32_t flags = same ? XNN_FLAG_TENSORFLOW_SAME_PADDING : 0;
        if (op.depthwise) {
          Check(xnn_define_depthwise_convolution_2d(subgraph, 0, 0, 0, 0, kh, kw, sh, sw, 1, 1, co,
                                                    ci, lo, hi, x.id, fid, bid, v.id, flags),
                name);
        } else {
          Check(xnn_define_convolution_2d(subgraph, 0, 0, 0, 0, kh, kw, sh, sw, 1, 1, 1, ci, co, lo,
                                          hi, x.id, fid, bid, v.id, flags),
                name);
        }
        break;
      }
      case Kind::kHardSwish: {
        const Value x = in(0);
        v.dims = x.dims;
        v.id = Define(v.dims);
        Check(xnn_define_hardswish(subgraph, x.id, v.id, 0), name);
        if (6 * op.c != 1.0f) {  // the graph's c is not quite 1/6 (tfjs_graph.h)
          const uint32_t k = Static({6 * op.c}, {1}), scaled = Define(v.dims);
          Check(xnn_define_multiply2(subgraph, -inf, inf, v.id, k, scaled, 0), name);
          v.id = scaled;
        }
        break;
      }
      case Kind::kHardSigmoid: {
        // relu6(x + 3) · c: an add clamped to [0, 6], then a multiply.
        const Value x = in(0);
        const uint32_t three = Static({3.0f}, {1}), c = Static({op.c}, {1});
        const uint32_t t = Define(x.dims);
        Check(xnn_define_add2(subgraph, 0.0f, 6.0f, x.id, three, t, 0), name);
        v.dims = x.dims;
        v.id = Define(v.dims);
        Check(xnn_define_multiply2(subgraph, -inf, inf, t, c, v.id, 0), name);
        break;
      }
      case Kind::kRelu:
      case Kind::kRelu6: {
        const Value x = in(0);
        v.dims = x.dims;
        v.id = Define(v.dims);
        Check(xnn_define_clamp(subgraph, 0.0f, op.kind == Kind::kRelu ? inf : 6.0f, x.id, v.id, 0),
              name);
        break;
      }
      case Kind::kSigmoid: {
        const Value x = in(0);
        v.dims = x.dims;
        v.id = Define(v.dims);
        Check(xnn_define_sigmoid(subgraph, x.id, v.id, 0), name);
        break;
      }
      case Kind::kAdd:
      case Kind::kMul: {
        Value a = in(0), b;
        if (op.scalar) {
          b.id = Static({*op.scalar}, {1});
          b.dims = {1, 1, 1, 1};
        } else {
          b = in(1);
        }
        v.dims = a.dims;  // numpy broadcasting over equal ranks
        for (size_t d = 0; d < v.dims.size(); ++d) v.dims[d] = std::max(a.dims[d], b.dims[d]);
        v.id = Define(v.dims);
        Check(op.kind == Kind::kMul ? xnn_define_multiply2(subgraph, -inf, inf, a.id, b.id, v.id, 0)
                                    : xnn_define_add2(subgraph, -inf, inf, a.id, b.id, v.id, 0),
              name);
        break;
      }
      case Kind::kMean: {
        const Value x = in(0);
        v.dims = {x.dims[0], 1, 1, x.dims[3]};
        v.id = Define(v.dims);
        Check(xnn_define_global_average_pooling_2d(subgraph, -inf, inf, x.id, v.id, 0), name);
        break;
      }
      case Kind::kResize: {
        const Value x = in(0);
        // TensorFlow's legacy sampling (no half-pixel centres) unless the node asks for them.
        const uint32_t flags = op.half_pixel_centers ? 0 : XNN_FLAG_TENSORFLOW_LEGACY_MODE;
        // The sizes are constants for the graph's own input; they scale with ours.
        const size_t graph_input = g.InputSide();
        v.dims = {x.dims[0], size_t(op.height) * input / graph_input,
                  size_t(op.width) * input / graph_input, x.dims[3]};
        v.id = Define(v.dims);
        Check(
            xnn_define_static_resize_bilinear_2d(subgraph, v.dims[1], v.dims[2], x.id, v.id, flags),
            name);
        break;
      }
      case Kind::kConcat: {
        // This XNNPACK has no concatenation: each input goes through a 1 × 1 convolution that
        // places its channels at their offset (weights 0 and 1, so exact), and the results are
        // added. About 3 % more multiply-adds than the network has.
        size_t total = 0;
        for (size_t k = 0; k < op.inputs.size(); ++k) total += in(k).dims[3];
        v.dims = in(0).dims;
        v.dims[3] = total;
        size_t offset = 0;
        uint32_t sum = XNN_INVALID_VALUE_ID;
        for (size_t k = 0; k < op.inputs.size(); ++k) {
          const Value x = in(k);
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
        break;
      }
    }
    return v;
  }

  void Build(const tfjs::Graph& g, const std::string& heat_name, const std::string& boxes_name,
             int input, int batch) {
    Check(xnn_create_subgraph(3, 0, &subgraph), "subgraph creation");
    const tfjs::Lowered lowered = tfjs::Lower(g, {heat_name, boxes_name});
    std::vector<Value> values;  // per op
    const float inf = std::numeric_limits<float>::infinity();
    for (const tfjs::Op& op : lowered.ops) {
      values.push_back(DefineOp(g, op, values, input, batch));
    }
    const Value heat_v = values[lowered.outputs[0]], boxes_v = values[lowered.outputs[1]];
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
