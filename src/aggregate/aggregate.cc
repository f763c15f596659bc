#include "aggregate/aggregate.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <set>

#include "framing/frame_sampler.h"
#include "util/disjoint_sets.h"
#include "util/error.h"
#include "util/majority.h"
#include "util/json_fields.h"

namespace sg3d {

void AggregationOptions::Check() const {
  if (weighting != "distance" && weighting != "score") {
    Fail("--weights: expected distance or score, got '", weighting, "'");
  }
  if (!(min_instance_fraction >= 0 && min_instance_fraction < 0.5)) {
    Fail("aggregate: min_instance_fraction must be in [0, 0.5)");
  }
  if (!(support_frames > 0)) Fail("aggregate: support_frames must be positive");
}

std::string AggregationOptions::ToJson() const {
  return nlohmann::json{{"weighting", weighting},
                        {"min_instance_fraction", min_instance_fraction},
                        {"support_frames", support_frames}}
      .dump();
}

AggregationOptions AggregationOptions::FromJson(const std::string& text) {
  const json_fields::OptionsJson j("aggregate options", text);
  AggregationOptions o;
  j.Get("weighting", &o.weighting);
  j.Get("min_instance_fraction", &o.min_instance_fraction);
  j.Get("support_frames", &o.support_frames);
  return o;
}

namespace {

// Panorama pixel-centre directions, separable: d = (cr[y] sc[x], sr[y], cr[y] cc[x]).
struct PanoTables {
  std::vector<float> sc, cc, cr, sr;
  PanoTables(int w, int h) : sc(w), cc(w), cr(h), sr(h) {
    for (int x = 0; x < w; ++x) {
      const double lon = 2 * M_PI * (x + 0.5) / w - M_PI;
      sc[x] = static_cast<float>(std::sin(lon));
      cc[x] = static_cast<float>(std::cos(lon));
    }
    for (int y = 0; y < h; ++y) {
      const double lat = M_PI / 2 - M_PI * (y + 0.5) / h;
      cr[y] = static_cast<float>(std::cos(lat));
      sr[y] = static_cast<float>(-std::sin(lat));
    }
  }
};

struct FlatDetection {
  size_t frame, index;
  std::string cls;
  double score, weight;
  std::vector<uint32_t> pixels;  // panorama pixels (row-major index) its mask covers
};

// Panorama pixels whose centres map into the detection's mask (gather: every panorama pixel is
// visited once, none is skipped, whatever the frame's resolution).
std::vector<uint32_t> CoveredPixels(int w, int h, const PanoTables& t, const FrameSpec& spec,
                                    const Detection& d) {
  const int s = spec.size, fw = spec.Width(), fh = spec.Height();
  std::vector<uint8_t> mask;
  if (d.mask) {
    mask = DecodeMask(*d.mask);
  } else {
    mask.assign(static_cast<size_t>(fw) * fh, 0);
    for (int y = std::max(0, int(d.bbox_y)); y < std::min(fh, int(std::ceil(d.bbox_y + d.bbox_h)));
         ++y) {
      for (int x = std::max(0, int(d.bbox_x));
           x < std::min(fw, int(std::ceil(d.bbox_x + d.bbox_w))); ++x) {
        mask[static_cast<size_t>(y) * fw + x] = 1;
      }
    }
  }
  if (spec.tile) {  // a tile of the camera's own image: the mask's pixels, moved
    std::vector<uint32_t> out;
    for (int y = 0; y < fh; ++y) {
      for (int x = 0; x < fw; ++x) {
        if (!mask[static_cast<size_t>(y) * fw + x]) continue;
        const int px = x + spec.tile->x0, py = y + spec.tile->y0;
        if (px < w && py < h)
          out.push_back(static_cast<uint32_t>(static_cast<size_t>(py) * w + px));
      }
    }
    return out;
  }
  // Panorama region: the image of the box boundary, unwrapped in longitude; the whole width if
  // the box holds a pole.
  const double bx0 = d.bbox_x, by0 = d.bbox_y, bx1 = d.bbox_x + d.bbox_w, by1 = d.bbox_y + d.bbox_h;
  double ymin = h, ymax = 0, xmin = 1e18, xmax = -1e18, prev = 0;
  bool first = true;
  constexpr int kSteps = 48;
  auto visit = [&](double fx, double fy) {
    const Eigen::Vector2d p = FramePixelToPanorama(spec, w, h, fx, fy);
    double x = p.x();
    if (!first) {
      while (x - prev > w / 2.0) x -= w;
      while (prev - x > w / 2.0) x += w;
    }
    first = false;
    prev = x;
    xmin = std::min(xmin, x);
    xmax = std::max(xmax, x);
    ymin = std::min(ymin, p.y());
    ymax = std::max(ymax, p.y());
  };
  for (int k = 0; k <= kSteps; ++k) visit(bx0 + (bx1 - bx0) * k / kSteps, by0);
  for (int k = 0; k <= kSteps; ++k) visit(bx1, by0 + (by1 - by0) * k / kSteps);
  for (int k = 0; k <= kSteps; ++k) visit(bx1 - (bx1 - bx0) * k / kSteps, by1);
  for (int k = 0; k <= kSteps; ++k) visit(bx0, by1 - (by1 - by0) * k / kSteps);
  bool full = xmax - xmin >= w - 2;
  for (const Eigen::Vector3d& pole : {Eigen::Vector3d(0, -1, 0), Eigen::Vector3d(0, 1, 0)}) {
    Eigen::Vector2d q;
    if (PanoramaDirectionToFrame(spec, pole, &q) && q.x() >= bx0 && q.x() <= bx1 && q.y() >= by0 &&
        q.y() <= by1) {
      full = true;
      if (pole.y() < 0)
        ymin = 0;
      else
        ymax = h;
    }
  }
  const int y0 = std::max(0, static_cast<int>(std::floor(ymin)) - 2);
  const int y1 = std::min(h - 1, static_cast<int>(std::ceil(ymax)) + 2);
  long x0 = full ? 0 : static_cast<long>(std::floor(xmin)) - 2;
  long x1 = full ? w - 1 : static_cast<long>(std::ceil(xmax)) + 2;
  if (x1 - x0 >= w) {
    x0 = 0;
    x1 = w - 1;
  }
  const Eigen::Matrix3f r = spec.PanoFromFrame().transpose().cast<float>();
  const PinholeModel m = spec.Model();
  const float f = static_cast<float>(m.fx()), c = static_cast<float>(m.cx());
  std::vector<uint32_t> out;
  for (int y = y0; y <= y1; ++y) {
    for (long xu = x0; xu <= x1; ++xu) {
      const int x = static_cast<int>(((xu % w) + w) % w);
      const Eigen::Vector3f dir(t.cr[y] * t.sc[x], t.sr[y], t.cr[y] * t.cc[x]);
      const Eigen::Vector3f q = r * dir;
      if (q.z() <= 0) continue;
      const float fx = f * q.x() / q.z() + c, fy = f * q.y() / q.z() + c;
      if (!(fx >= 0 && fx < s && fy >= 0 && fy < s)) continue;
      if (mask[static_cast<size_t>(fy) * s + static_cast<size_t>(fx)]) {
        out.push_back(static_cast<uint32_t>(static_cast<size_t>(y) * w + x));
      }
    }
  }
  return out;
}

}  // namespace

PanoramaAggregation AggregatePanorama(int w, int h, const std::vector<FrameDetections>& frames,
                                      const AggregationOptions& options, bool wraps) {
  options.Check();
  const size_t n = static_cast<size_t>(w) * h;
  const PanoTables tables(w, h);
  PanoramaAggregation result;
  result.outcomes.resize(frames.size());

  std::vector<FlatDetection> dets;
  for (size_t f = 0; f < frames.size(); ++f) {
    const double cx = frames[f].spec.Width() / 2.0, cy = frames[f].spec.Height() / 2.0;
    result.outcomes[f].resize(frames[f].detections.size());
    for (size_t i = 0; i < frames[f].detections.size(); ++i) {
      const Detection& d = frames[f].detections[i];
      const double dist = std::hypot(d.bbox_x + d.bbox_w / 2 - cx, d.bbox_y + d.bbox_h / 2 - cy);
      const double weight = options.weighting == "score" ? d.score : d.score / std::max(dist, 1.0);
      dets.push_back({f, i, d.cls, d.score, weight, {}});
    }
  }
  tbb::parallel_for(size_t{0}, dets.size(), [&](size_t k) {
    const auto& fd = frames[dets[k].frame];
    dets[k].pixels = CoveredPixels(w, h, tables, fd.spec, fd.detections[dets[k].index]);
  });

  // Votes per class, then the per-pixel argmax. `label` holds class index + 1 (0 = none).
  std::vector<std::string> classes;
  std::map<std::string, int> class_index;
  for (const auto& d : dets) {
    if (class_index.emplace(d.cls, static_cast<int>(classes.size())).second) {
      classes.push_back(d.cls);
    }
  }
  auto vote = [&](auto class_of, std::vector<uint16_t>* label) {
    std::vector<float> best(n, 0.0f);
    label->assign(n, 0);
    std::vector<float> acc(n, 0.0f);
    for (size_t c = 0; c < classes.size(); ++c) {
      std::vector<uint32_t> touched;
      for (const auto& d : dets) {
        if (class_of(d) != static_cast<int>(c)) continue;
        for (uint32_t p : d.pixels) {
          if (acc[p] == 0.0f) touched.push_back(p);
          acc[p] += static_cast<float>(d.weight);
        }
      }
      for (uint32_t p : touched) {
        if (acc[p] > best[p]) {
          best[p] = acc[p];
          (*label)[p] = static_cast<uint16_t>(c + 1);
        }
        acc[p] = 0.0f;
      }
    }
  };
  std::vector<uint16_t> label;
  vote([&](const FlatDetection& d) { return class_index.at(d.cls); }, &label);

  // Relabel each detection by the most prevalent per-pixel label under its mask.
  std::vector<int> final_class(dets.size());
  for (size_t k = 0; k < dets.size(); ++k) {
    std::map<int, size_t> hist;
    for (uint32_t p : dets[k].pixels) {
      if (label[p]) ++hist[label[p] - 1];
    }
    // Ties keep the detector's own class.
    final_class[k] = MajorityPreferring(hist, class_index.at(dets[k].cls));
  }

  // Paint with the relabelled detections (per-pixel argmax again, so classes do not overlap),
  // then connected components per class, 8-connected, wrapping across the left/right seam.
  std::vector<uint16_t> painted;
  vote([&](const FlatDetection& d) { return final_class[&d - dets.data()]; }, &painted);
  DisjointSets sets(n);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const size_t p = static_cast<size_t>(y) * w + x;
      const uint16_t c = painted[p];
      if (!c) continue;
      const int left = (x + w - 1) % w;
      if ((wraps || x > 0) && painted[static_cast<size_t>(y) * w + left] == c) {
        sets.Union(static_cast<uint32_t>(p),
                   static_cast<uint32_t>(static_cast<size_t>(y) * w + left));
      }
      if (y == 0) continue;
      for (int dx : {-1, 0, 1}) {
        if (!wraps && (x + dx < 0 || x + dx >= w)) continue;
        const size_t q = static_cast<size_t>(y - 1) * w + (x + dx + w) % w;
        if (painted[q] == c) sets.Union(static_cast<uint32_t>(p), static_cast<uint32_t>(q));
      }
    }
  }
  std::map<uint32_t, uint32_t> root_to_label;
  std::vector<uint32_t> instance_map(n, 0);
  std::vector<size_t> sizes;
  for (size_t p = 0; p < n; ++p) {
    if (!painted[p]) continue;
    const uint32_t root = sets.Find(static_cast<uint32_t>(p));
    auto [it, inserted] = root_to_label.emplace(root, static_cast<uint32_t>(sizes.size() + 1));
    if (inserted) sizes.push_back(0);
    instance_map[p] = it->second;
    ++sizes[it->second - 1];
  }
  // Drop slivers and renumber.
  const size_t min_pixels = static_cast<size_t>(options.min_instance_fraction * n);
  std::vector<uint32_t> renumber(sizes.size() + 1, 0);
  uint32_t next = 0;
  for (size_t i = 0; i < sizes.size(); ++i) {
    if (sizes[i] >= std::max<size_t>(min_pixels, 1)) renumber[i + 1] = ++next;
  }
  std::vector<uint16_t> instance_class(next + 1, 0);
  for (size_t p = 0; p < n; ++p) {
    instance_map[p] = renumber[instance_map[p]];
    if (instance_map[p]) instance_class[instance_map[p]] = painted[p];
  }

  // Instance scores and the detection → instance links.
  std::vector<double> score_sum(next + 1, 0.0), overlap_sum(next + 1, 0.0);
  std::vector<std::set<size_t>> frames_of(next + 1);
  for (size_t k = 0; k < dets.size(); ++k) {
    std::map<uint32_t, size_t> overlap;
    for (uint32_t p : dets[k].pixels) {
      const uint32_t i = instance_map[p];
      if (i && instance_class[i] == final_class[k] + 1) ++overlap[i];
    }
    DetectionOutcome& out = result.outcomes[dets[k].frame][dets[k].index];
    out.weight = dets[k].weight;
    out.final_cls = classes[final_class[k]];
    size_t most = 0;
    for (const auto& [i, count] : overlap) {
      score_sum[i] += dets[k].score * count;
      overlap_sum[i] += count;
      frames_of[i].insert(dets[k].frame);
      if (count > most) {
        most = count;
        out.instance = static_cast<int>(i) - 1;
      }
    }
  }
  const auto rles = EncodeLabels(instance_map.data(), h, w);
  result.instances.resize(next);
  for (const auto& [i, rle] : rles) {
    PanoInstanceResult& inst = result.instances[i - 1];
    inst.cls = classes[instance_class[i] - 1];
    inst.mask = rle;
    inst.frames = static_cast<int>(frames_of[i].size());
    const double mean = overlap_sum[i] > 0 ? score_sum[i] / overlap_sum[i] : 0.0;
    inst.score = mean * (1.0 - std::exp(-inst.frames / options.support_frames));
  }
  return result;
}

}  // namespace sg3d
