// COCO instance evaluation, following pycocotools' COCOeval (iouType segm) exactly where it
// applies: IoU thresholds 0.50:0.05:0.95, greedy matching in score order (each detection takes
// the unmatched ground truth of highest IoU ≥ t), at most 100 detections per image and class,
// 101-point interpolated precision, AP per class and then the mean over classes that have
// ground truth, AR = mean recall at 100 detections. No crowd regions, one area range ("all").
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

namespace sg3d {

struct EvalGt {
  std::string cls;
};
struct EvalDt {
  std::string cls;
  double score = 0;
};
struct EvalImage {
  std::vector<EvalGt> gts;
  std::vector<EvalDt> dts;
};

struct CocoScores {
  double ap = 0, ap50 = 0, ap75 = 0, ar = 0;
};

struct CocoResult {
  CocoScores all;  // means over classes with ground truth
  std::map<std::string, CocoScores> per_class;
  size_t images = 0, gts = 0, dts = 0;
};

// np.linspace(start, stop, num) (endpoint included), bit for bit: pycocotools' IoU and recall
// thresholds are np.linspace(.5, .95, 10) and np.linspace(0, 1, 101).
std::vector<double> Linspace(double start, double stop, int num);

// `iou(image, dt, gt)` gives the IoU of detection dt and ground truth gt of one image.
CocoResult EvaluateCoco(const std::vector<EvalImage>& images,
                        const std::function<double(size_t, size_t, size_t)>& iou,
                        int max_dets = 100);

}  // namespace sg3d
