// The TensorFlow.js graph model (model JSON + weights binary), and its one lowering to typed ops
// (Lower) that both CenterNet runtimes build their networks from (centernet.cc: OpenCV DNN;
// centernet_xnnpack.cc: XNNPACK). Internal to src/detect. Tensors stay in TensorFlow's layout
// (NHWC maps, HWIO filters).
#pragma once

#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace sg3d::tfjs {

using Json = nlohmann::json;

struct Tensor {
  std::vector<int> shape;
  std::vector<float> values;  // float16 and int32 weights are widened to float
};

class Graph {
 public:
  // Throws sg3d::Error naming the file if one is malformed or the weights do not match.
  Graph(const std::string& json_path, const std::string& bin_path);

  const std::string& path() const { return json_path_; }
  const Json& Node(const std::string& name) const;      // fails if absent
  const Tensor& Weight(const std::string& name) const;  // fails if absent
  bool IsConst(const std::string& name) const { return Node(name)["op"] == "Const"; }
  // The side of the placeholder's square N × side × side × 3 input; fails for another shape.
  size_t InputSide() const;
  // A node's inputs without control marks (^) and output indices (:k).
  std::vector<std::string> Inputs(const Json& node) const;

  // MobileNetV3's activations arrive as four nodes each: x · relu6(x + 3) · c (hard swish) and
  // relu6(x + 3) · c (hard sigmoid, in the squeeze-and-excite branches), c ≈ 1/6. For the final
  // Mul of either pattern, its x and c; else nothing. Both runtimes build one activation from
  // it, then scale by 6c: c is a float16 weight (0.16663), and the runtimes' activations have
  // 1/6 built in. Without that scale the outputs drift 2·10⁻³ from TensorFlow.js's.
  struct HardActivation {
    std::string input;
    float c = 1.0f / 6;
  };
  std::optional<HardActivation> HardSwish(const Json& mul) const;
  std::optional<HardActivation> HardSigmoid(const Json& mul) const;

 private:
  bool IsScalar(const std::string& name, float value) const;
  // The non-constant input of a two-input node whose other input is a scalar near `value`,
  // and that scalar.
  std::optional<std::pair<std::string, float>> OtherThan(const Json& node, float value) const;
  std::optional<std::string> Relu6Plus3(const std::string& name) const;

  std::string json_path_;
  Json model_;
  std::map<std::string, const Json*> nodes_;
  std::map<std::string, Tensor> weights_;
};

// One op of the network as both runtimes build it: the graph lowered once (Lower), every
// attribute read and checked there, so that a runtime only maps ops to its own layers.
// Identity nodes are folded away; MobileNetV3's four-node activations become one op each.
struct Op {
  enum class Kind {
    kInput,        // the placeholder: N × side × side × 3
    kConv,         // _FusedConv2D, Conv2D, (Fused)DepthwiseConv2dNative
    kHardSwish,    // x · relu6(x + 3) · c
    kHardSigmoid,  // relu6(x + 3) · c
    kRelu,
    kRelu6,
    kSigmoid,
    kAdd,          // Add, AddV2: two inputs (broadcast), or one and `scalar`
    kMul,          // likewise
    kMean,         // over H and W, keep_dims (a global average pool)
    kResize,       // ResizeBilinear, without align_corners
    kConcat,       // ConcatV2 over channels
  };
  enum class Activation { kNone, kRelu, kRelu6 };

  Kind kind = Kind::kInput;
  std::string name;            // the graph node's (for errors)
  std::vector<size_t> inputs;  // indices of earlier ops
  // kConv: TensorFlow's filter (HWIO; depthwise H W C multiplier) and bias (null: none), both
  // owned by the graph; strides; SAME (else VALID) padding; the fused activation.
  const Tensor* filter = nullptr;
  const Tensor* bias = nullptr;
  bool depthwise = false;
  int stride_h = 1, stride_w = 1;
  bool same_padding = true;
  Activation activation = Activation::kNone;
  float c = 1.0f / 6;           // kHardSwish, kHardSigmoid (Graph::HardActivation)
  std::optional<float> scalar;  // kAdd, kMul with a constant operand
  // kResize: the output size for the graph's own input side (InputSide()); sampling.
  int height = 0, width = 0;
  bool half_pixel_centers = false;
};

struct Lowered {
  std::vector<Op> ops;          // each after its inputs
  std::vector<size_t> outputs;  // the ops of the names asked for, in their order
};

// The ops `outputs` need, in the order of a depth-first walk from each output in turn (inputs
// in their order), so that a runtime that builds them in this order numbers its layers as it
// would walking the graph itself. Fails naming the file and the node for an op or attribute
// that neither runtime supports.
Lowered Lower(const Graph& g, const std::vector<std::string>& outputs);

}  // namespace sg3d::tfjs
