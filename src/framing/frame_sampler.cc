#include "framing/frame_sampler.h"

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <map>
#include <mutex>
#include <tuple>

#include "util/error.h"

namespace sg3d {
namespace {

constexpr int kPad = 2;  // columns wrapped onto each side of the panorama for the seam

using Key = std::tuple<double, double, int>;  // pitch, fov, size
Key KeyOf(const FrameSpec& s) { return {s.pitch_deg, s.fov_deg, s.size}; }

}  // namespace

Eigen::Vector2d FramePixelToPanorama(const FrameSpec& spec, int w, int h, double x, double y) {
  const Eigen::Vector3d d = spec.PanoFromFrame() * spec.Model().PixelToRay(x, y);
  return EquirectangularModel(w, h).RayToPixel(d);
}

bool PanoramaDirectionToFrame(const FrameSpec& spec, const Eigen::Vector3d& d,
                              Eigen::Vector2d* xy) {
  return spec.Model().Project(spec.PanoFromFrame().transpose() * d, xy);
}

struct FrameSampler::Impl {
  int w, h;
  std::map<Key, std::pair<cv::Mat, cv::Mat>> maps;  // yaw-0 maps into the padded panorama
  cv::Mat pano;    // padded BGR
  cv::Mat labels;  // padded, CV_32F (ids exact below 2^24)

  // Shifted copy of a base map for the spec's yaw: x in the padded panorama, wrapped.
  void ShiftedMaps(const FrameSpec& spec, cv::Mat* mx, cv::Mat* my) const {
    auto it = maps.find(KeyOf(spec));
    if (it == maps.end()) throw InternalError(__FILE__, __LINE__, "frame maps not prepared");
    const float shift = static_cast<float>(spec.yaw_deg / 360.0 * w);
    const cv::Mat& bx = it->second.first;
    mx->create(bx.size(), CV_32F);
    const float lo = kPad - 0.5f, hi = kPad + w - 0.5f, fw = static_cast<float>(w);
    for (int r = 0; r < bx.rows; ++r) {
      const float* src = bx.ptr<float>(r);
      float* dst = mx->ptr<float>(r);
      for (int c = 0; c < bx.cols; ++c) {
        float x = src[c] + shift;
        x -= fw * std::floor((x - lo) / fw);  // into [lo, hi)
        dst[c] = x < hi ? x : x - fw;
      }
    }
    *my = it->second.second;
  }
};

FrameSampler::FrameSampler(int w, int h) : impl_(std::make_unique<Impl>()) {
  impl_->w = w;
  impl_->h = h;
}

FrameSampler::~FrameSampler() = default;

void FrameSampler::Prepare(const std::vector<FrameSpec>& specs) {
  for (const FrameSpec& s : specs) {
    const Key key = KeyOf(s);
    if (impl_->maps.count(key)) continue;
    FrameSpec base = s;
    base.yaw_deg = 0;
    cv::Mat mx(s.size, s.size, CV_32F), my(s.size, s.size, CV_32F);
    const Eigen::Matrix3d r = base.PanoFromFrame();
    const PinholeModel model = base.Model();
    const EquirectangularModel pano(impl_->w, impl_->h);
    cv::parallel_for_(cv::Range(0, s.size), [&](const cv::Range& rows) {
      for (int y = rows.start; y < rows.end; ++y) {
        for (int x = 0; x < s.size; ++x) {
          const Eigen::Vector2d p = pano.RayToPixel(r * model.PixelToRay(x + 0.5, y + 0.5));
          // remap puts pixel centres on integers: continuous (u, v) is (u − ½, v − ½) there.
          mx.at<float>(y, x) = static_cast<float>(p.x() - 0.5 + kPad);
          my.at<float>(y, x) = static_cast<float>(p.y() - 0.5);
        }
      }
    });
    impl_->maps.emplace(key, std::make_pair(mx, my));
  }
}

void FrameSampler::SetPanorama(const Image8& pano) {
  SG3D_CHECK(pano.width == impl_->w && pano.height == impl_->h && pano.channels == 3);
  const cv::Mat src(pano.height, pano.width, CV_8UC3, const_cast<uint8_t*>(pano.data.data()));
  cv::copyMakeBorder(src, impl_->pano, 0, 0, kPad, kPad, cv::BORDER_WRAP);
}

void FrameSampler::SetLabels(const LabelImage& labels) {
  SG3D_CHECK(labels.width == impl_->w && labels.height == impl_->h && labels.channels == 1);
  const cv::Mat src(labels.height, labels.width, CV_32S,
                    const_cast<uint32_t*>(labels.data.data()));
  cv::Mat f;
  src.convertTo(f, CV_32F);
  cv::copyMakeBorder(f, impl_->labels, 0, 0, kPad, kPad, cv::BORDER_WRAP);
}

void FrameSampler::SampleColor(const FrameSpec& spec, Image8* out) const {
  SG3D_CHECK(!impl_->pano.empty(), "SetPanorama first");
  cv::Mat mx, my;
  impl_->ShiftedMaps(spec, &mx, &my);
  out->Resize(spec.size, spec.size, 3);
  cv::Mat dst(spec.size, spec.size, CV_8UC3, out->data.data());
  cv::remap(impl_->pano, dst, mx, my, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
}

void FrameSampler::SampleLabels(const FrameSpec& spec, LabelImage* out) const {
  SG3D_CHECK(!impl_->labels.empty(), "SetLabels first");
  cv::Mat mx, my;
  impl_->ShiftedMaps(spec, &mx, &my);
  cv::Mat f;
  cv::remap(impl_->labels, f, mx, my, cv::INTER_NEAREST, cv::BORDER_REPLICATE);
  out->Resize(spec.size, spec.size, 1);
  cv::Mat dst(spec.size, spec.size, CV_32S, out->data.data());
  f.convertTo(dst, CV_32S);
}

}  // namespace sg3d
