#include "framing/frame_stage.h"

#include <nlohmann/json.hpp>

#include "db/readers.h"
#include "framing/frame_set.h"
#include "sql/frame_stage_sql.h"
#include "util/error.h"
#include "util/json_fields.h"

namespace sg3d {

void FrameOptions::Check() const {
  MakeFrameSet(frame_set);
  if (image_stride < 1 || image_stride > 10000) {
    Fail("--image-stride: expected 1 to 10000, got ", image_stride);
  }
  ImageTiles(PinholeModel(64, 64, 64, 64, 32, 32), image_frames);
}

std::string FrameOptions::ToJson() const {
  return nlohmann::json{
      {"frame_set", frame_set}, {"image_frames", image_frames}, {"image_stride", image_stride}}
      .dump();
}

FrameOptions FrameOptions::FromJson(const std::string& text) {
  FrameOptions o;
  const json_fields::OptionsJson j("frame options", text);
  j.Get("frame_set", &o.frame_set);
  j.Get("image_frames", &o.image_frames);
  j.Get("image_stride", &o.image_stride);
  return o;
}

FrameReader::FrameReader(db::Database& db) : statement_(db.Prepare(sql::kFramesOfCamera)) {}

std::vector<FrameRow> FrameReader::Of(const db::PanoramaRow& camera) {
  std::vector<FrameRow> rows;
  statement_.BindAll(camera.id);
  while (statement_.Step()) {
    FrameRow row{statement_.Int(0),
                 statement_.Text(1),
                 {statement_.Double(2), statement_.Double(3), statement_.Double(4),
                  static_cast<int>(statement_.Int(5))}};
    const std::optional<int64_t> x0 = statement_.OptInt(6), y0 = statement_.OptInt(7),
                                 w = statement_.OptInt(8), h = statement_.OptInt(9);
    if (x0 && y0 && w && h) {
      if (!camera.pinhole || *x0 < 0 || *y0 < 0 || *w < 1 || *h < 1 || *x0 + *w > camera.width ||
          *y0 + *h > camera.height) {
        Fail(row.name, ": frame tile ", *x0, ",", *y0, " ", *w, "x", *h,
             " is not inside pinhole camera '", camera.name, "' (", camera.width, "x",
             camera.height, ")");
      }
      row.spec.tile =
          FrameSpec::Tile{static_cast<int>(*x0), static_cast<int>(*y0),
                          camera.pinhole->Crop(static_cast<int>(*x0), static_cast<int>(*y0),
                                               static_cast<int>(*w), static_cast<int>(*h))};
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

FrameResult RunFrame(db::StageScope& scope, const FrameOptions& options) {
  db::Database& db = scope.db();
  const std::vector<FrameSpec> specs = MakeFrameSet(options.frame_set);
  const std::string set_name =
      options.frame_set.find(':') == std::string::npos ? options.frame_set : std::string("custom");
  FrameResult result;
  scope.ClearOutputs();
  db::Statement insert = db.Prepare(sql::kInsertFrame);
  size_t pinhole_index = 0;
  for (const db::PanoramaRow& p : db::ReadCameraImages(db)) {
    if (p.pinhole) {
      if (pinhole_index++ % options.image_stride != 0) continue;
      ++result.images;
      for (const FrameSpec& s : ImageTiles(*p.pinhole, options.image_frames)) {
        insert.Run(p.id, "image", p.name + "_" + s.Suffix(), 0.0, 0.0, s.fov_deg, s.size,
                   s.tile->x0, s.tile->y0, s.Width(), s.Height());
        ++result.frames;
      }
      continue;
    }
    ++result.panoramas;
    for (const FrameSpec& s : specs) {
      insert.Run(p.id, set_name, p.name + "_" + s.Suffix(), s.yaw_deg, s.pitch_deg, s.fov_deg,
                 s.size, std::nullopt, std::nullopt, std::nullopt, std::nullopt);
      ++result.frames;
    }
  }
  if (result.panoramas + result.images == 0) {
    Fail(db.path(), ": no panoramas or images to frame (run ingest first)");
  }
  std::string summary = std::to_string(result.frames) + " frames";
  if (result.panoramas) {
    summary += " (" + set_name + ") on " + std::to_string(result.panoramas) + " panoramas";
  }
  if (result.images) {
    summary += std::string(result.panoramas ? " and" : "") + " on " +
               std::to_string(result.images) + " images (" + options.image_frames +
               (options.image_stride > 1 ? ", every " + std::to_string(options.image_stride) +
                                               "th of " + std::to_string(pinhole_index)
                                         : std::string()) +
               ")";
  }
  scope.Commit(options.ToJson(), static_cast<int64_t>(result.frames), summary);
  return result;
}

}  // namespace sg3d
