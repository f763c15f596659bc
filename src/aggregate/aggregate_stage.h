// Stage 4, aggregate (docs/FRAMING.md): per panorama, the detections of its frames become
// `pano_instance` rows of stage 'aggregate'; each detection gets its weight, final class and
// instance.
#pragma once

#include "aggregate/aggregate.h"
#include "db/stage_scope.h"

namespace sg3d {

struct AggregateOptions {
  AggregationOptions aggregation;
  void Check() const { aggregation.Check(); }
  std::string ToJson() const { return aggregation.ToJson(); }
  static AggregateOptions FromJson(const std::string& text) {
    return {AggregationOptions::FromJson(text)};
  }
};

struct AggregateResult {
  size_t panoramas = 0, detections = 0, instances = 0;
};

// Replaces earlier aggregate (and project) instances inside `scope`.
AggregateResult RunAggregate(db::StageScope& scope, const AggregateOptions& options);

}  // namespace sg3d
