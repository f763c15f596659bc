#include "framing/frame_stage.h"

#include <algorithm>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "db/mesh_store.h"
#include "db/readers.h"
#include "framing/frame_set.h"
#include "framing/image_choice.h"
#include "geometry/structure.h"
#include "raycast/raycast_scene.h"
#include "sql/frame_stage_sql.h"
#include "util/error.h"
#include "util/json_fields.h"
#include "util/progress.h"

namespace sg3d {

void FrameOptions::Check() const {
  MakeFrameSet(frame_set);
  if (image_stride < 1 || image_stride > 10000) {
    Fail("--image-stride: expected 1 to 10000, got ", image_stride);
  }
  if (!(image_coverage >= 0 && image_coverage <= 1)) {
    Fail("--image-coverage: expected a share in [0, 1], got ", image_coverage);
  }
  if (max_images < 0) Fail("--max-images: expected 0 (no bound) or more, got ", max_images);
  if (image_coverage_views < 1 || image_coverage_views > 1000) {
    Fail("--image-coverage-views: expected 1 to 1000, got ", image_coverage_views);
  }
  ImageTiles(PinholeModel(64, 64, 64, 64, 32, 32), image_frames);
}

std::string FrameOptions::ToJson() const {
  return nlohmann::json{
      {"frame_set", frame_set},           {"image_frames", image_frames},
      {"image_stride", image_stride},     {"max_images", max_images},
      {"image_coverage", image_coverage}, {"image_coverage_views", image_coverage_views}}
      .dump();
}

FrameOptions FrameOptions::FromJson(const std::string& text) {
  FrameOptions o;
  const json_fields::OptionsJson j("frame options", text);
  j.Get("frame_set", &o.frame_set);
  j.Get("image_frames", &o.image_frames);
  j.Get("image_stride", &o.image_stride);
  o.max_images = 0;  // stages recorded before the bound existed framed every candidate
  j.Get("max_images", &o.max_images);
  j.Get("image_coverage", &o.image_coverage);
  j.Get("image_coverage_views", &o.image_coverage_views);
  return o;
}

std::string ImageChoiceText(const FrameOptions& o, int used_stride) {
  const int k = used_stride > 0 ? used_stride : o.image_stride;
  const char* suffix = k % 100 >= 11 && k % 100 <= 13 ? "th"
                       : k % 10 == 1                  ? "st"
                       : k % 10 == 2                  ? "nd"
                       : k % 10 == 3                  ? "rd"
                                                      : "th";
  std::string text = k > 1 ? "every " + std::to_string(k) + suffix : "every one";
  if (k != o.image_stride) {
    text += ", raised from " + std::to_string(o.image_stride) + " by --max-images " +
            std::to_string(o.max_images);
  }
  if (o.image_coverage > 0) {
    char share[32];
    std::snprintf(share, sizeof share, "%g", o.image_coverage);
    text += std::string(", by coverage (") + share + " new, " +
            std::to_string(o.image_coverage_views) +
            (o.image_coverage_views == 1 ? " view)" : " views)");
  }
  return text;
}

int EffectiveImageStride(const FrameOptions& o, size_t images) {
  if (o.max_images <= 0 || images == 0) return o.image_stride;
  // ceil(images / k) <= max_images  <=>  k >= ceil(images / max_images)
  const size_t cap = static_cast<size_t>(o.max_images);
  return std::max(o.image_stride, static_cast<int>((images + cap - 1) / cap));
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
  const std::vector<db::PanoramaRow> cameras = db::ReadCameraImages(db);
  // The candidates: every k-th pinhole image in id order (the capture's order), k the stride,
  // raised where more than max_images would pass it.
  const size_t pinholes = static_cast<size_t>(std::count_if(
      cameras.begin(), cameras.end(), [](const db::PanoramaRow& c) { return c.pinhole; }));
  result.image_stride = EffectiveImageStride(options, pinholes);
  std::vector<bool> framed(cameras.size(), false);
  size_t pinhole_index = 0;
  for (size_t i = 0; i < cameras.size(); ++i) {
    if (cameras[i].pinhole && pinhole_index++ % result.image_stride == 0) framed[i] = true;
  }
  result.pinholes = pinhole_index;
  if (options.image_coverage > 0 && pinhole_index > 0) {
    std::vector<size_t> index;
    std::vector<PosedImage> images;
    for (size_t i = 0; i < cameras.size(); ++i) {
      if (!framed[i]) continue;
      index.push_back(i);
      images.push_back({cameras[i].world_from_camera, *cameras[i].pinhole});
    }
    const Mesh mesh = db::ReadMesh(db);
    const RaycastScene scene(mesh);
    CoverageChoice choice;
    choice.min_new_share = options.image_coverage;
    choice.views = options.image_coverage_views;
    Progress progress("frame", "images weighed by coverage", images.size());
    const std::vector<bool> chosen =
        ChooseByCoverage(mesh, StructureFaces(mesh), scene, images, choice, &progress);
    for (size_t k = 0; k < index.size(); ++k) framed[index[k]] = chosen[k];
  }
  for (size_t i = 0; i < cameras.size(); ++i) {
    const db::PanoramaRow& p = cameras[i];
    if (p.pinhole) {
      if (!framed[i]) continue;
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
  if (result.pinholes) {
    summary += std::string(result.panoramas ? " and" : "") + " on " +
               std::to_string(result.images) + " of " + std::to_string(result.pinholes) +
               " images (" + options.image_frames + "; " +
               ImageChoiceText(options, result.image_stride) + ")";
  }
  scope.Commit(options.ToJson(), static_cast<int64_t>(result.frames), summary);
  return result;
}

}  // namespace sg3d
