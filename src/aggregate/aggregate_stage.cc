#include "aggregate/aggregate_stage.h"

#include "db/readers.h"
#include "framing/frame_stage.h"
#include "sql/aggregate_sql.h"
#include "util/error.h"

namespace sg3d {

AggregateResult RunAggregate(db::StageScope& scope, const AggregateOptions& options) {
  options.Check();
  db::Database& db = scope.db();
  AggregateResult result;
  scope.ClearOutputs();
  FrameReader frame_reader(db);
  db::Statement dets_of = db.Prepare(sql::kAggregateDetections);
  db::Statement insert = db.Prepare(sql::kInsertAggregateInstance);
  db::Statement update = db.Prepare(sql::kUpdateDetectionOutcome);
  size_t frames_seen = 0;
  size_t images = 0;
  for (const db::PanoramaRow& pano : db::ReadCameraImages(db)) {
    const int64_t camera = pano.id;
    const int w = pano.width, h = pano.height;
    std::vector<FrameDetections> frames;
    std::vector<std::vector<int64_t>> ids;
    for (const FrameRow& row : frame_reader.Of(pano)) {
      ++frames_seen;
      FrameDetections fd;
      fd.spec = row.spec;
      ids.emplace_back();
      dets_of.BindAll(row.id);
      while (dets_of.Step()) {
        Detection d;
        d.cls = dets_of.Text(1);
        d.score = dets_of.Double(2);
        d.bbox_x = dets_of.Double(3);
        d.bbox_y = dets_of.Double(4);
        d.bbox_w = dets_of.Double(5);
        d.bbox_h = dets_of.Double(6);
        if (!dets_of.IsNull(7)) {
          try {
            d.mask = RleFromString(dets_of.Text(7), fd.spec.Height(), fd.spec.Width());
          } catch (const Error& e) {
            Fail(db.path(), ": detection ", dets_of.Int(0), ": mask_rle: ", e.what());
          }
        }
        fd.detections.push_back(std::move(d));
        ids.back().push_back(dets_of.Int(0));
      }
      frames.push_back(std::move(fd));
    }
    if (frames.empty()) continue;
    ++(pano.pinhole ? images : result.panoramas);
    const PanoramaAggregation agg =
        AggregatePanorama(w, h, frames, options.aggregation, !pano.pinhole);
    std::vector<int64_t> instance_ids;
    for (const PanoInstanceResult& inst : agg.instances) {
      int x, y, bw, bh;
      inst.mask.BoundingBox(&x, &y, &bw, &bh);
      insert.Run(camera, inst.cls, inst.score, static_cast<int64_t>(inst.mask.Area()), x, y, bw, bh,
                 RleToString(inst.mask));
      instance_ids.push_back(db.LastInsertRowId());
    }
    result.instances += agg.instances.size();
    for (size_t f = 0; f < frames.size(); ++f) {
      for (size_t i = 0; i < frames[f].detections.size(); ++i) {
        const DetectionOutcome& o = agg.outcomes[f][i];
        std::optional<int64_t> instance;
        if (o.instance >= 0) instance = instance_ids[o.instance];
        update.Run(ids[f][i], o.weight, o.final_cls, instance);
        ++result.detections;
      }
    }
  }
  if (frames_seen == 0) Fail(db.path(), ": no frames to aggregate (run frame and detect first)");
  scope.Commit(options.ToJson(), static_cast<int64_t>(result.instances),
               std::to_string(result.instances) + " camera instances from " +
                   std::to_string(result.detections) + " detections on " +
                   std::to_string(result.panoramas) + " panoramas" +
                   (images ? " and " + std::to_string(images) + " images" : ""));
  return result;
}

}  // namespace sg3d
