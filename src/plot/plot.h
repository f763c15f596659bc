// Pictures of a database (sg3d plot): a floor plan, and a panorama with its instances.
#pragma once

#include <cstdint>
#include <string>

#include "db/database.h"

namespace sg3d {

struct PlanOptions {
  double pixels_per_metre = 80;
};

// Floor `number`: rooms filled by scene category and labelled, objects outlined (oriented
// box) and labelled, cameras marked with their heading; north (+y) up. Writes a PNG.
void PlotFloorPlan(db::Database& db, int number, const std::string& png,
                   const PlanOptions& options = {});

// The camera's image with the instances of `stage` (empty: project if present, else
// aggregate, else ground_truth) filled, outlined and labelled "class #object score".
void PlotPanorama(db::Database& db, int64_t camera_id, const std::string& png,
                  const std::string& stage = "");

// A camera given as people name it: its id (digits) or its name ("pano_003"). Fails naming the
// database when there is no such camera.
int64_t FindCamera(db::Database& db, const std::string& id_or_name);

}  // namespace sg3d
