#include "framing/frame_stage.h"

#include <nlohmann/json.hpp>

#include "db/readers.h"
#include "framing/frame_set.h"
#include "sql/frame_stage_sql.h"
#include "util/error.h"
#include "util/json_fields.h"

namespace sg3d {

void FrameOptions::Check() const { MakeFrameSet(frame_set); }

std::string FrameOptions::ToJson() const { return nlohmann::json{{"frame_set", frame_set}}.dump(); }

FrameOptions FrameOptions::FromJson(const std::string& text) {
  FrameOptions o;
  json_fields::OptionsJson("frame options", text).Get("frame_set", &o.frame_set);
  return o;
}

FrameReader::FrameReader(db::Database& db) : statement_(db.Prepare(sql::kFramesOfCamera)) {}

std::vector<FrameRow> FrameReader::Of(int64_t camera_id) {
  std::vector<FrameRow> rows;
  statement_.BindAll(camera_id);
  while (statement_.Step()) {
    rows.push_back({statement_.Int(0),
                    statement_.Text(1),
                    {statement_.Double(2), statement_.Double(3), statement_.Double(4),
                     static_cast<int>(statement_.Int(5))}});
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
  for (const db::PanoramaRow& p : db::ReadPanoramas(db)) {
    ++result.panoramas;
    for (const FrameSpec& s : specs) {
      insert.Run(p.id, set_name, p.name + "_" + s.Suffix(), s.yaw_deg, s.pitch_deg, s.fov_deg,
                 s.size);
      ++result.frames;
    }
  }
  if (result.panoramas == 0) Fail(db.path(), ": no panoramas to frame (run ingest first)");
  scope.Commit(options.ToJson(), static_cast<int64_t>(result.frames),
               std::to_string(result.frames) + " frames (" + set_name + ") on " +
                   std::to_string(result.panoramas) + " panoramas");
  return result;
}

}  // namespace sg3d
