#include "eval/coco_eval.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <set>

namespace sg3d {

std::vector<double> Linspace(double start, double stop, int num) {
  // numpy's order of operations: step = (stop − start) / (num − 1); y_i = i · step + start;
  // the last value is `stop` itself. (i · (stop − start) / (num − 1) differs by an ulp at
  // i = 35, 41, 47, 57, 69, 70, 82, 83, 94, 95 of 0..1 and at i = 7 of 0.5..0.95.)
  std::vector<double> y(static_cast<size_t>(num));
  const double step = num > 1 ? (stop - start) / (num - 1) : 0.0;
  for (int i = 0; i < num; ++i) y[i] = static_cast<double>(i) * step + start;
  if (num > 1) y.back() = stop;
  return y;
}

CocoResult EvaluateCoco(const std::vector<EvalImage>& images,
                        const std::function<double(size_t, size_t, size_t)>& iou, int max_dets) {
  // pycocotools' thresholds, bit for bit: a class whose recall lands exactly on a threshold
  // counts the same here as there.
  const std::vector<double> iou_thrs = Linspace(0.5, 0.95, 10);
  const std::vector<double> rec_thrs = Linspace(0.0, 1.0, 101);
  CocoResult result;
  result.images = images.size();
  std::set<std::string> classes;
  for (const auto& im : images) {
    for (const auto& g : im.gts) classes.insert(g.cls);
    result.gts += im.gts.size();
    result.dts += im.dts.size();
  }
  double sum_ap = 0, sum_ap50 = 0, sum_ap75 = 0, sum_ar = 0;
  for (const std::string& cls : classes) {
    // Per IoU threshold: (score, is true positive) of every kept detection, and the number of
    // ground truths.
    std::vector<std::vector<std::pair<double, bool>>> marks(iou_thrs.size());
    size_t npig = 0;
    for (size_t im = 0; im < images.size(); ++im) {
      std::vector<size_t> g, d;
      for (size_t k = 0; k < images[im].gts.size(); ++k) {
        if (images[im].gts[k].cls == cls) g.push_back(k);
      }
      for (size_t k = 0; k < images[im].dts.size(); ++k) {
        if (images[im].dts[k].cls == cls) d.push_back(k);
      }
      npig += g.size();
      // Score order, stable (numpy's mergesort on −score), then the first max_dets.
      std::stable_sort(d.begin(), d.end(), [&](size_t a, size_t b) {
        return images[im].dts[a].score > images[im].dts[b].score;
      });
      if (static_cast<int>(d.size()) > max_dets) d.resize(max_dets);
      std::vector<std::vector<double>> ious(d.size(), std::vector<double>(g.size()));
      for (size_t i = 0; i < d.size(); ++i) {
        for (size_t j = 0; j < g.size(); ++j) ious[i][j] = iou(im, d[i], g[j]);
      }
      for (size_t t = 0; t < iou_thrs.size(); ++t) {
        std::vector<bool> taken(g.size(), false);
        for (size_t i = 0; i < d.size(); ++i) {
          double best = std::min(iou_thrs[t], 1 - 1e-10);
          int m = -1;
          for (size_t j = 0; j < g.size(); ++j) {
            if (taken[j]) continue;
            if (ious[i][j] < best) continue;
            best = ious[i][j];
            m = static_cast<int>(j);
          }
          if (m >= 0) taken[m] = true;
          marks[t].emplace_back(images[im].dts[d[i]].score, m >= 0);
        }
      }
    }
    CocoScores s;
    double ap_sum = 0, ar_sum = 0;
    for (size_t t = 0; t < iou_thrs.size(); ++t) {
      auto& mk = marks[t];
      std::stable_sort(mk.begin(), mk.end(),
                       [](const auto& a, const auto& b) { return a.first > b.first; });
      std::vector<double> rc(mk.size()), pr(mk.size());
      double tp = 0, fp = 0;
      for (size_t i = 0; i < mk.size(); ++i) {
        (mk[i].second ? tp : fp) += 1;
        rc[i] = npig ? tp / npig : 0;
        pr[i] = tp / (tp + fp + std::numeric_limits<double>::epsilon());
      }
      const double recall = mk.empty() ? 0 : rc.back();
      for (size_t i = pr.size(); i-- > 1;) pr[i - 1] = std::max(pr[i - 1], pr[i]);
      double ap = 0;
      for (double r : rec_thrs) {
        const size_t idx = std::lower_bound(rc.begin(), rc.end(), r) - rc.begin();
        if (idx < pr.size()) ap += pr[idx];
      }
      ap /= rec_thrs.size();
      ap_sum += ap;
      ar_sum += recall;
      if (t == 0) s.ap50 = ap;
      if (t == 5) s.ap75 = ap;
    }
    s.ap = ap_sum / iou_thrs.size();
    s.ar = ar_sum / iou_thrs.size();
    result.per_class[cls] = s;
    sum_ap += s.ap;
    sum_ap50 += s.ap50;
    sum_ap75 += s.ap75;
    sum_ar += s.ar;
  }
  if (!classes.empty()) {
    const double n = static_cast<double>(classes.size());
    result.all = {sum_ap / n, sum_ap50 / n, sum_ap75 / n, sum_ar / n};
  }
  return result;
}

}  // namespace sg3d
