// sg3d: a 3D Scene Graph database. `sg3d COMMAND --help` describes each command.
#include <tbb/global_control.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <memory>
#include <string>

#include "cli/commands.h"
#include "sg3d/version.h"
#include "util/error.h"

namespace {

struct Command {
  const char* name;
  const char* summary;
  int (*run)(int argc, char** argv);
};

constexpr Command kCommands[] = {
    {"synth", "write a synthetic building: a native scan and its ground truth (gt.db)",
     sg3d::cli::RunSynth},
    {"ingest", "read a scan folder into a database (building, cameras, mesh)",
     sg3d::cli::RunIngest},
    {"export", "views of buildings with objects, masks, relationships: COCO and JSON for training",
     sg3d::cli::RunExport},
    {"export-graph", "a building's graph as NetworkX node-link JSON, for graph tools",
     sg3d::cli::RunExportGraph},
    {"convert", "write a dataset's folder (--format) as a native scan folder, for inspection",
     sg3d::cli::RunConvert},
    {"truth", "build a ground-truth database from a scan and per-face object labels",
     sg3d::cli::RunTruth},
    {"check", "does each panorama's pose line up with the mesh? (edges, per camera)",
     sg3d::cli::RunCheck},
    {"build",
     "run the pipeline on a scan: ingest, frame, detect, aggregate, project, rooms, "
     "attributes, relations",
     sg3d::cli::RunBuild},
    {"detect", "run the real CenterNet COCO detector on any image (boxes)",
     sg3d::cli::RunDetectImage},
    {"frames", "frames export DB --out DIR: the frames as JPEG + index.json, for outside detectors",
     sg3d::cli::RunFrames},
    {"eval",
     "a prediction against ground truth: COCO AP/AR (panoramas, mesh), counts, rooms, poses",
     sg3d::cli::RunEval},
    {"set", "set a settable attribute by hand (recorded as a manual change)", sg3d::cli::RunSet},
    {"merge", "merge two objects or two rooms by hand (a manual change, undoable)",
     sg3d::cli::RunMerge},
    {"split", "split faces off an object by hand (a manual change, undoable)", sg3d::cli::RunSplit},
    {"reshape", "give an object a drawn mask's faces, or add a missed object (undoable)",
     sg3d::cli::RunReshape},
    {"undo", "undo a manual change (a set, a merge, a split or a reshape)", sg3d::cli::RunUndo},
    {"plot", "draw a floor plan (--floor N) or a panorama with its instances (--camera ID)",
     sg3d::cli::RunPlot},
    {"sql",
     "run SQL with the query functions (visibility, occlusion, spatial order and relations, masks)",
     sg3d::cli::RunSql},
    {"show", "an object's, room's or camera's relationships, readably (--camera for a view)",
     sg3d::cli::RunShow},
    {"mask", "an object's amodal, visible or occluded mask in a camera, as PNG",
     sg3d::cli::RunMask},
    {"info", "row counts, schema version and stage history of a database", sg3d::cli::RunInfo},
    {"migrate",
     "upgrade a database of an older schema to this sg3d's (commands that write do it too)",
     sg3d::cli::RunMigrate},
    {"batch",
     "whole datasets: plan a manifest, run it here (--jobs) or on Slurm / GNU parallel, status",
     sg3d::cli::RunBatch},
    {"catalog", "gather the graphs of many building databases into one SQLite file to query",
     sg3d::cli::RunCatalog},
    {"serve", "a local web page to look at, verify and correct the graph (--edit)",
     sg3d::cli::RunServe},
    {"demo", "synthesise a building, build its scene graph, evaluate, query and draw it",
     sg3d::cli::RunDemo},
};

void PrintUsage(std::FILE* out) {
  std::fprintf(out, "sg3d %s: a 3D Scene Graph database (Armeni et al., ICCV 2019)\n\n",
               sg3d::kVersion);
  std::fprintf(out, "usage: sg3d COMMAND [OPTIONS]   (sg3d COMMAND --help for its options)\n\n");
  std::fprintf(out, "commands:\n");
  for (const Command& c : kCommands) std::fprintf(out, "  %-8s %s\n", c.name, c.summary);
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2) {
    PrintUsage(stderr);
    return 2;
  }
  const std::string name = argv[1];
  if (name == "--version" || name == "version") {
    std::printf("sg3d %s\n", sg3d::kVersion);
    return 0;
  }
  if (name == "--help" || name == "-h" || name == "help") {
    PrintUsage(stdout);
    return 0;
  }
  for (const Command& c : kCommands) {
    if (name != c.name) continue;
    try {
      // SG3D_THREADS=N: at most N worker threads (sg3d batch gives each build its share of the
      // cores; a Slurm task its --cpus-per-task).
      std::unique_ptr<tbb::global_control> threads;
      if (const char* t = std::getenv("SG3D_THREADS"); t && *t) {
        char* end = nullptr;
        const long n = std::strtol(t, &end, 10);
        if (*end != '\0' || n < 1 || n > 4096) {
          throw sg3d::Error(std::string("SG3D_THREADS: expected a positive integer, got '") + t +
                            "'");
        }
        threads = std::make_unique<tbb::global_control>(
            tbb::global_control::max_allowed_parallelism, static_cast<size_t>(n));
      }
      return c.run(argc - 1, argv + 1);
    } catch (const sg3d::Error& e) {
      std::fprintf(stderr, "sg3d %s: error: %s\n", c.name, e.what());
      return 1;
    } catch (const std::exception& e) {
      std::fprintf(stderr, "sg3d %s: internal error: %s\n", c.name, e.what());
      return 3;
    }
  }
  std::fprintf(stderr, "sg3d: unknown command '%s' (sg3d --help lists them)\n", name.c_str());
  return 2;
}
