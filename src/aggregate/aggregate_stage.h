// Stage 4, aggregate (DESIGN §5.4): per panorama, the detections of its frames become
// `pano_instance` rows of stage 'aggregate'; each detection gets its weight, final class and
// instance.
#pragma once

#include "aggregate/aggregate.h"
#include "db/database.h"

namespace sg3d {

struct AggregateStageResult {
  size_t panoramas = 0, detections = 0, instances = 0;
};

// Replaces earlier aggregate (and project) instances in one transaction.
AggregateStageResult RunAggregate(db::Database& db, const AggregateOptions& options);

}  // namespace sg3d
