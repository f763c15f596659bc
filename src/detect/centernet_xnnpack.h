// The CenterNet graph as an XNNPACK runtime (Debian's libxnnpack-dev: the CPU kernels behind
// TensorFlow Lite, with AVX-512 depthwise and 1 × 1 convolutions). Internal to src/detect; the
// public face is CenterNet (centernet.h). Tensors are NHWC float32, as the TensorFlow graph has
// them, so filters need no reordering beyond HWIO → OHWI.
#pragma once

#include <cstddef>
#include <memory>
#include <string>

namespace sg3d {

namespace tfjs {
class Graph;
}

class XnnNetwork {
 public:
  // The subgraph from the placeholder to the nodes `heat` and `boxes`, for `batch` inputs of
  // input × input × 3. Each pass runs on the caller's thread. Throws sg3d::Error naming the
  // model file for an op it cannot express.
  XnnNetwork(const tfjs::Graph& graph, const std::string& heat, const std::string& boxes, int input,
             int batch = 1);
  ~XnnNetwork();
  XnnNetwork(const XnnNetwork&) = delete;
  XnnNetwork& operator=(const XnnNetwork&) = delete;

  // Floats past an input's end that a pass may read (and ignore): allocate them.
  static constexpr size_t kInputPadding = 4;

  // One pass over input × input × 3 RGB values (0…255), row by row. Not thread-safe: one pass
  // at a time per network. The outputs stay valid until the next pass.
  void Run(const float* input);
  // grid_h × grid_w × classes scores and grid_h × grid_w × 4 box sides (NHWC).
  const float* heat() const;
  const float* boxes() const;
  int classes() const;
  int grid_h() const;
  int grid_w() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace sg3d
