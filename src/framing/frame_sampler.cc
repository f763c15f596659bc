#include "framing/frame_sampler.h"

#include <cmath>
#include <map>
#include <mutex>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <tuple>

#include "util/error.h"

namespace sg3d {
namespace {

constexpr int kPad = 2;  // columns wrapped onto each side of the panorama for the seam

using Key = std::tuple<double, double, int>;  // pitch, fov, size
Key KeyOf(const FrameSpec& s) { return {s.pitch_deg, s.fov_deg, s.size}; }

}  // namespace

Eigen::Vector2d FramePixelToPanorama(const FrameSpec& spec, int w, int h, double x, double y) {
  if (spec.tile) return {x + spec.tile->x0, y + spec.tile->y0};
  const Eigen::Vector3d d = spec.PanoFromFrame() * spec.Model().PixelToRay(x, y);
  return EquirectangularModel(w, h).RayToPixel(d);
}

bool PanoramaDirectionToFrame(const FrameSpec& spec, const Eigen::Vector3d& d,
                              Eigen::Vector2d* xy) {
  return spec.Model().Project(spec.PanoFromFrame().transpose() * d, xy);
}

struct FrameSampler::Impl {
  int w, h;
  std::map<Key, std::pair<cv::Mat, cv::Mat>> maps;  // yaw-0 maps into the doubled images
  cv::Mat pano;                                     // doubled BGR
  cv::Mat labels;                                   // doubled, CV_32F (ids exact below 2^24)
  cv::Mat label_scratch;

  // A tile's pixels in the bound (doubled, padded) images.
  cv::Rect TileRect(const FrameSpec& spec) const {
    const cv::Rect r(kPad + spec.tile->x0, spec.tile->y0, spec.Width(), spec.Height());
    SG3D_CHECK(spec.tile->x0 >= 0 && spec.tile->y0 >= 0 && spec.tile->x0 + spec.Width() <= w &&
                   spec.tile->y0 + spec.Height() <= h,
               "tile outside the image");
    return r;
  }

  // The base map for the spec's (pitch, FoV, size), shifted by its yaw. The bound images hold
  // the panorama twice side by side (plus the seam pads), so a shift in [0, W) never wraps and
  // costs one vectorised add.
  void ShiftedMaps(const FrameSpec& spec, cv::Mat* mx, cv::Mat* my) const {
    auto it = maps.find(KeyOf(spec));
    if (it == maps.end()) throw InternalError(__FILE__, __LINE__, "frame maps not prepared");
    double shift = std::fmod(spec.yaw_deg / 360.0 * w, static_cast<double>(w));
    if (shift < 0) shift += w;
    cv::add(it->second.first, cv::Scalar(shift), *mx);
    *my = it->second.second;
  }
};

// out = [last kPad columns | src | src | first kPad columns], reusing out's memory.
void Doubled(const cv::Mat& src, cv::Mat* out) {
  out->create(src.rows, 2 * src.cols + 2 * kPad, src.type());
  src.copyTo((*out)(cv::Rect(kPad, 0, src.cols, src.rows)));
  src.copyTo((*out)(cv::Rect(kPad + src.cols, 0, src.cols, src.rows)));
  src(cv::Rect(src.cols - kPad, 0, kPad, src.rows)).copyTo((*out)(cv::Rect(0, 0, kPad, src.rows)));
  src(cv::Rect(0, 0, kPad, src.rows))
      .copyTo((*out)(cv::Rect(kPad + 2 * src.cols, 0, kPad, src.rows)));
}

FrameSampler::FrameSampler(int w, int h) : impl_(std::make_unique<Impl>()) {
  impl_->w = w;
  impl_->h = h;
}

FrameSampler::~FrameSampler() = default;

void FrameSampler::Prepare(const std::vector<FrameSpec>& specs) {
  for (const FrameSpec& s : specs) {
    if (s.tile) continue;  // a tile is a crop: no map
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
  Doubled(src, &impl_->pano);
}

void FrameSampler::SetLabels(const LabelImage& labels) {
  SG3D_CHECK(labels.width == impl_->w && labels.height == impl_->h && labels.channels == 1);
  const cv::Mat src(labels.height, labels.width, CV_32S, const_cast<uint32_t*>(labels.data.data()));
  src.convertTo(impl_->label_scratch, CV_32F);
  Doubled(impl_->label_scratch, &impl_->labels);
}

void FrameSampler::SampleColor(const FrameSpec& spec, Image8* out) const {
  SG3D_CHECK(!impl_->pano.empty(), "SetPanorama first");
  if (spec.tile) {
    out->Resize(spec.Width(), spec.Height(), 3);
    impl_->pano(impl_->TileRect(spec))
        .copyTo(cv::Mat(spec.Height(), spec.Width(), CV_8UC3, out->data.data()));
    return;
  }
  thread_local cv::Mat mx;  // reused: fresh pages cost more than the remap here
  cv::Mat my;
  impl_->ShiftedMaps(spec, &mx, &my);
  out->Resize(spec.size, spec.size, 3);
  cv::Mat dst(spec.size, spec.size, CV_8UC3, out->data.data());
  cv::remap(impl_->pano, dst, mx, my, cv::INTER_LINEAR, cv::BORDER_REPLICATE);
}

void FrameSampler::SampleLabels(const FrameSpec& spec, LabelImage* out) const {
  SG3D_CHECK(!impl_->labels.empty(), "SetLabels first");
  if (spec.tile) {
    out->Resize(spec.Width(), spec.Height(), 1);
    impl_->labels(impl_->TileRect(spec))
        .convertTo(cv::Mat(spec.Height(), spec.Width(), CV_32S, out->data.data()), CV_32S);
    return;
  }
  thread_local cv::Mat mx, f;
  cv::Mat my;
  impl_->ShiftedMaps(spec, &mx, &my);
  cv::remap(impl_->labels, f, mx, my, cv::INTER_NEAREST, cv::BORDER_REPLICATE);
  out->Resize(spec.size, spec.size, 1);
  cv::Mat dst(spec.size, spec.size, CV_32S, out->data.data());
  f.convertTo(dst, CV_32S);
}

}  // namespace sg3d
