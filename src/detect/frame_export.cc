#include "detect/frame_export.h"

#include <tbb/parallel_for.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "db/readers.h"
#include "framing/frame_sampler.h"
#include "framing/frame_stage.h"
#include "framing/image_io.h"
#include "sql/detect_sql.h"
#include "util/error.h"
#include "util/limits.h"

namespace sg3d {

size_t ExportFrames(db::Database& db, const std::string& out_dir,
                    const FrameExportOptions& options) {
  std::filesystem::create_directories(out_dir);
  nlohmann::ordered_json index;
  index["info"] = {{"description", "frames exported by sg3d"}, {"database", db.path()}};
  index["images"] = nlohmann::ordered_json::array();
  index["categories"] = nlohmann::ordered_json::array();
  db::Statement classes = db.Prepare(sql::kAllClassesFull);
  while (classes.Step()) {
    index["categories"].push_back(
        {{"id", classes.Int(0)}, {"name", classes.Text(1)}, {"supercategory", classes.Text(2)}});
  }
  size_t written = 0;
  FrameReader frame_reader(db);
  for (const db::PanoramaRow& p : db::ReadCameraImages(db)) {
    const std::vector<FrameRow> items = frame_reader.Of(p);
    if (items.empty()) continue;
    // Frame names become file names inside out_dir: ingest refuses such camera names, and a
    // database edited by hand must not write elsewhere either.
    for (const FrameRow& it : items) {
      if (!limits::NameProblem(it.name).empty()) {
        Fail(db.path(), ": frame ", it.id, ": name '", it.name, "' is not a file name (it ",
             limits::NameProblem(it.name), ")");
      }
    }
    Image8 pano;
    ReadPanoramaImage(p, &pano);
    FrameSampler sampler(pano.width, pano.height);
    std::vector<FrameSpec> specs;
    for (const FrameRow& it : items) specs.push_back(it.spec);
    sampler.Prepare(specs);
    sampler.SetPanorama(pano);
    tbb::parallel_for(size_t{0}, items.size(), [&](size_t i) {
      Image8 frame;
      sampler.SampleColor(items[i].spec, &frame);
      WriteColorImage(frame, (std::filesystem::path(out_dir) / (items[i].name + ".jpg")).string(),
                      options.jpeg_quality);
    });
    for (const FrameRow& it : items) {
      index["images"].push_back({{"id", it.id},
                                 {"file_name", it.name + ".jpg"},
                                 {"width", it.spec.Width()},
                                 {"height", it.spec.Height()},
                                 {"camera", p.name},
                                 {"yaw", it.spec.yaw_deg},
                                 {"pitch", it.spec.pitch_deg},
                                 {"fov", it.spec.fov_deg}});
      ++written;
    }
  }
  if (written == 0) Fail(db.path(), ": no frames to export (run `sg3d build --until frame` first)");
  const std::string index_path = (std::filesystem::path(out_dir) / "index.json").string();
  std::ofstream out(index_path);
  if (!out) Fail(index_path, ": cannot open for writing");
  out << index.dump(1) << "\n";
  return written;
}

}  // namespace sg3d
