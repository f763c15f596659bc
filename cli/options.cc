#include "cli/options.h"

#include <cstdio>
#include <filesystem>

#include "datasets/formats.h"
#include "db/database.h"
#include "db/info.h"
#include "eval/truth.h"
#include "pipeline/stage_registry.h"

namespace sg3d::cli {

void AddSynthOptions(CLI::App& app, SynthOptions* o) {
  app.add_option("--seed", o->seed, "random seed; the same seed gives the same building")
      ->capture_default_str();
  app.add_option("--floors", o->floors, "storeys")->capture_default_str();
  app.add_option("--rooms", o->rooms, "rooms per floor")->capture_default_str();
  app.add_option("--pano-width", o->pano_width, "panorama width in pixels (height is half)")
      ->capture_default_str();
  app.add_option("--pose-noise", o->pose_noise_m, "registration error: σ of position, m")
      ->capture_default_str();
  app.add_option("--pose-noise-deg", o->pose_noise_deg, "registration error: σ of rotation, °")
      ->capture_default_str();
  app.add_option("--vertex-noise", o->vertex_noise_m, "σ of mesh vertex noise, m")
      ->capture_default_str();
  app.add_option("--fragmentation", o->fragmentation, "probability a surface patch is detached")
      ->capture_default_str();
  app.add_option("--mesh", o->mesh,
                 "scanned mesh: model (the building's triangles, noisy) or depth (scanner-like: "
                 "made from each panorama's depth, vertices on the pixel rays)")
      ->capture_default_str();
  app.add_option("--scan-width", o->scan_width,
                 "--mesh depth: width of each panorama's depth image (height is half)")
      ->capture_default_str();
  app.add_option("--holes", o->hole_fraction, "fraction of mesh faces removed, in clusters")
      ->capture_default_str();
  app.add_option("--max-cameras-per-room", o->max_cameras_per_room)->capture_default_str();
  app.add_flag("!--no-mirror", o->mirror, "leave out the bathroom mirror");
  app.add_flag("!--no-picture", o->picture, "leave out the framed picture");
  app.add_option("--walk", o->walk_frames,
                 "also render a walk of N posed pinhole frames (frames/; docs/SYNTH.md)")
      ->capture_default_str();
  app.add_option("--walk-width", o->walk_width, "the walk's frame width, px")
      ->capture_default_str();
  app.add_option("--walk-height", o->walk_height, "the walk's frame height, px")
      ->capture_default_str();
  app.add_option("--walk-fov", o->walk_fov, "the walk's horizontal field of view, degrees")
      ->capture_default_str();
  app.add_option("--walk-k1", o->walk_k1, "the walk lens's radial distortion k1 (OpenCV's)")
      ->capture_default_str();
  app.add_option("--walk-k2", o->walk_k2, "the walk lens's radial distortion k2")
      ->capture_default_str();
  app.add_flag("!--no-panoramas", o->panoramas,
               "write no panoramas: the walk's frames are the scan's only cameras");
}

SynthResult SynthesizeWithTruth(const std::string& dir, const SynthOptions& o) {
  const SynthResult r = Synthesize(dir, o);
  auto db = db::Database::Open(r.gt_db, db::Database::Mode::kExisting);
  CompleteTruth(*db);
  return r;
}

void PrintSynth(const std::string& dir, const SynthResult& r) {
  std::printf(
      "synthesised %s: %zu floor(s), %zu rooms, %zu objects, %zu panoramas, %zu images, %zu "
      "faces\n",
      dir.c_str(), r.floors, r.rooms, r.objects, r.panoramas, r.images, r.faces);
  std::printf("ground truth: %s\n", r.gt_db.c_str());
}

void PrintIngest(const std::string& db, const IngestResult& r) {
  std::printf("ingested into %s: %zu panoramas, %zu images, %zu vertices, %zu faces", db.c_str(),
              r.panoramas, r.images, r.vertices, r.faces);
  if (r.degenerate_faces) std::printf(" (%zu degenerate, kept)", r.degenerate_faces);
  std::printf("\n");
}

std::string DefaultWorkDir(const std::string& db_path) { return db_path + ".sources"; }

void AddSourceOptions(CLI::App& app, IngestOptions* o) {
  std::string formats;
  for (const DatasetFormat& f : DefaultDatasetFormats()) formats += "\n  " + f.name + ": " + f.summary;
  app.add_option("--format", o->source.format, "layout of SCAN (docs/DATASETS.md):" + formats)
      ->capture_default_str();
  app.add_option("--building", o->source.building,
                 "building name (default: the scan's, the model's, area's or house's)");
  app.add_option("--annotations", o->source.annotations,
                 "gibson: the 3D Scene Graph file (default: SCAN/3DSceneGraph_<model>.npz)");
  app.add_option("--work-dir", o->source.work_dir,
                 "where a dataset reader keeps what it makes (default: DB.sources)");
  app.add_option("--quaternion-tolerance", o->source.quaternion_tolerance,
                 "largest accepted | |q| - 1 | of a pose rotation")
      ->capture_default_str();
}

std::string StageList() {
  std::string out = "Stages, in order (db::StageScope: each one transaction, one stage_run row):";
  for (const StageEntry& s : DefaultStages().stages()) {
    out +=
        "\n  " + s.name + std::string(s.name.size() < 11 ? 11 - s.name.size() : 1, ' ') + s.summary;
  }
  return out;
}

void AddBuildOptions(CLI::App& app, BuildOptions* o) {
  app.add_option("--from", o->from, "first stage to run (" + DefaultStages().Names() + ")")
      ->default_str(DefaultStages().stages().front().name);
  app.add_option("--until", o->until, "last stage to run (default: all)");
  app.add_option("--frames", o->frame.frame_set,
                 "frame set: paper225, ring24, cube6 or yaw:pitch:fov[:size],... (default: "
                 "paper225, the paper's; ring24 with --detector centernet)");
  app.add_option("--image-frames", o->frame.image_frames,
                 "a posed pinhole image's frames: whole (the image itself, resized to the "
                 "detector's input) or tiles:S (S x S tiles at the image's own resolution)")
      ->default_str("whole");
  app.add_option("--image-stride", o->frame.image_stride,
                 "frame every k-th posed pinhole image only (a 30 Hz capture's neighbours see "
                 "the same pixels)")
      ->capture_default_str();
  app.add_option("--max-images", o->frame.max_images,
                 "frame at most this many posed pinhole images: a larger capture's stride is "
                 "raised to fit (0: no bound)")
      ->capture_default_str();
  app.add_option("--image-coverage", o->frame.image_coverage,
                 "frame a posed pinhole image only when this share of the surface it sees well "
                 "is new (seen well by fewer than --image-coverage-views framed images); 0: off")
      ->capture_default_str();
  app.add_option("--image-coverage-views", o->frame.image_coverage_views,
                 "with --image-coverage: framed images a surface needs to be covered")
      ->capture_default_str();
  // The real detector's default frames: ring24 keeps paper225's AP at a tenth of its passes
  // (docs/BENCHMARKS.md); an explicit --frames always wins.
  app.parse_complete_callback([&app, o] {
    if (app.count("--frames") == 0 && o->detect.detector == "centernet") {
      o->frame.frame_set = "ring24";
    }
  });
  app.add_option("--detector", o->detect.detector,
                 "oracle (simulated from the scan's ground truth), import:FILE (COCO results), "
                 "centernet (real, CPU)")
      ->capture_default_str();
  app.add_option("--model-dir", o->detect.centernet.model_dir,
                 "CenterNet files (default: $SG3D_MODEL_DIR or ~/.cache/sg3d/centernet)");
  app.add_option("--centernet-runtime", o->detect.centernet.runtime,
                 "centernet: xnnpack (frames side by side, one core each) or opencv")
      ->capture_default_str();
  app.add_option("--centernet-input", o->detect.centernet.input,
                 "centernet: side of the square input in pixels (multiple of 32)")
      ->capture_default_str();
  app.add_option("--centernet-prior", o->detect.centernet.geometry_prior,
                 "centernet: drop boxes whose mesh surface cannot be their class (on/off)")
      ->capture_default_str();
  app.add_option("--threshold", o->detect.score_threshold,
                 "keep detections with score >= this (default: the detector's, 0.7 for oracle "
                 "and import, 0.3 for centernet)");
  app.add_option("--oracle-seed", o->detect.oracle.seed, "seed of the simulated detector")
      ->capture_default_str();
  app.add_option("--oracle-truth", o->detect.oracle_truth,
                 "oracle: its ground-truth database (default: the scan's; needed for datasets)");
  app.add_option("--oracle-distractors", o->detect.oracle_distractors,
                 "oracle: its distractor surfaces (default: the scan's)");
  // The simulated detector's error terms (docs/ORACLE.md): raise them for a weaker detector.
  app.add_option("--oracle-miss", o->detect.oracle.miss_base,
                 "oracle: miss probability of a fully visible object")
      ->capture_default_str();
  app.add_option("--oracle-confusion", o->detect.oracle.confusion_base,
                 "oracle: mislabel probability of a fully visible object")
      ->capture_default_str();
  app.add_option("--oracle-boundary", o->detect.oracle.boundary_noise_px,
                 "oracle: masks dilated or eroded by up to this many frame pixels")
      ->capture_default_str();
  app.add_option("--oracle-spurious", o->detect.oracle.spurious_rate,
                 "oracle: random false detections per frame (Poisson mean)")
      ->capture_default_str();
  app.add_option("--weights", o->aggregate.aggregation.weighting,
                 "aggregation weights: distance (score / distance to the frame centre, the "
                 "paper) or score (the official code)")
      ->capture_default_str();
  app.add_option("--mvc", o->project.mvc.mode,
                 "multi-view consistency: full (weighted, two rounds: the paper) or none (per-face "
                 "majority: the pano-projection baseline)")
      ->capture_default_str();
  app.add_option("--mvc-weights", o->project.mvc.view_weights,
                 "a view's weight on a face: distance (1 / distance, the paper's) or "
                 "distance-angle (that x the cosine of the view angle)")
      ->capture_default_str();
  app.add_option("--max-views-per-face", o->project.mvc.max_views_per_face,
                 "the strongest views of a face that vote (a walk's frames; 0: all)")
      ->capture_default_str();
  app.add_option("--single-view-frames", o->project.mvc.min_single_view_frames,
                 "an object only one panorama supports needs this many frames' detections")
      ->capture_default_str();
  app.add_option("--refine-rounds", o->project.mvc.refine_rounds,
                 "pose refinement against the mesh before projection (--mvc full): rounds of "
                 "refine and re-label, 0 projects from the registered poses")
      ->capture_default_str();
  app.add_flag("!--no-depth-refine", o->project.mvc.depth_refine,
               "refine posed RGB-D frames' poses by outlines like any image, not by their depth");
  app.add_option("--room-cell", o->rooms.segment.cell, "room segmentation grid cell, m")
      ->capture_default_str();
  app.add_option("--passage-width", o->rooms.segment.passage_width,
                 "openings up to this width (doors) separate rooms, m")
      ->capture_default_str();
  app.add_option("--min-room-area", o->rooms.segment.min_room_area,
                 "smaller segmented rooms join the neighbour they share most with, m^2")
      ->capture_default_str();
  app.add_option("--voxel-size", o->attributes.voxel_size,
                 "edge of the building-wide voxel grid (voxel occupancy), m")
      ->capture_default_str();
}

void WithNewDatabase(const std::string& db_path, const std::function<void(db::Database&)>& work) {
  const std::filesystem::path file(db_path);
  const bool existed = std::filesystem::exists(file);
  if (file.has_parent_path()) std::filesystem::create_directories(file.parent_path());
  auto db = db::Database::Open(db_path, db::Database::Mode::kCreate);
  try {
    work(*db);
  } catch (...) {
    const bool empty = !existed && db::ReadInfo(*db).stages.empty();
    db.reset();
    if (empty) {
      for (const char* suffix : {"", "-wal", "-shm"}) std::filesystem::remove(db_path + suffix);
    }
    throw;
  }
}

}  // namespace sg3d::cli
