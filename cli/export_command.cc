// sg3d export: training data (src/export), its formats from the export format table.
#include <CLI/CLI.hpp>
#include <algorithm>
#include <cstdio>

#include "cli/commands.h"
#include "cli/parse.h"
#include "export/export.h"
#include "export/graph_json.h"

namespace sg3d::cli {

int RunExport(int argc, char** argv) {
  CLI::App app{
      "Export views of one or more buildings with their objects (visible and amodal masks, "
      "boxes, occlusion, truncation, rooms) and relationships, as COCO instances files (one per "
      "split), the scene-graph h5 files of the Scene-Graph-Benchmark lineage and one JSON per "
      "image, with the images as JPEG (docs/EXPORT.md).",
      "sg3d export"};
  std::vector<std::string> dbs;
  std::string out;
  ExportOptions o;
  app.add_option("DB", dbs, "databases (one dataset: unique image ids, one category list)")
      ->required();
  app.add_option("--out", out, "output folder (must be empty unless --force)")->required();
  app.add_option("--views", o.views,
                 "panoramas, frames:SET, sample:N[,fov=A-B][,pitch=A-B][,size=S|WxH][,seed=K], "
                 "cameras:FILE, crops[:SIZE][,every]; several allowed")
      ->capture_default_str();
  std::string formats;
  for (const ExportFormat& f : DefaultExportFormats()) formats += "\n  " + f.name + ": " + f.summary;
  app.add_option("--format", o.formats, "file formats, several allowed (a,b or a b):" + formats)
      ->delimiter(',')
      ->capture_default_str();
  app.add_option("--source", o.source, "objects: automatic (and manual) or ground_truth")
      ->capture_default_str();
  app.add_flag("--accepted-only", o.accepted_only,
               "only objects a person accepted (sg3d serve --edit, or sg3d set ... review)");
  app.add_option("--min-score", o.min_score, "leave out objects scored below")
      ->capture_default_str();
  app.add_option("--min-visible-pixels", o.min_visible_pixels,
                 "leave an object out of a view where it shows fewer pixels")
      ->capture_default_str();
  app.add_option("--min-visible-fraction", o.min_visible_fraction, "or less of its amodal mask")
      ->capture_default_str();
  app.add_option("--min-occlusion-fraction", o.min_occlusion_fraction,
                 "an 'occludes' relationship only where the occluder hides at least this share of "
                 "the other's amodal mask")
      ->capture_default_str();
  app.add_option("--classes", o.classes, "only these COCO classes (a,b or a b)")->delimiter(',');
  app.add_option("--split", o.split, "splits name=share,... summing to 1")->capture_default_str();
  app.add_option("--split-by", o.split_by, "kept whole in one split: room or building")
      ->capture_default_str();
  app.add_option("--seed", o.seed, "seed of the split")->capture_default_str();
  app.add_option("--quality", o.jpeg_quality, "JPEG quality")->capture_default_str();
  app.add_flag("--force", o.force, "replace the export in a non-empty folder");
  app.add_flag("--resume", o.resume,
               "continue an export into the same folder with the same options (needs json)");
  app.add_flag("--render", o.render,
               "cameras:FILE away from every panorama: render the mesh's own colours (marked "
               "\"rendered\": true)");
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  const ExportResult r = Export(dbs, out, o);
  std::printf(
      "exported %zu views (%zu taken from the earlier run), %zu objects, %zu "
      "relationships to %s\n",
      r.views, r.resumed, r.objects, r.relationships, out.c_str());
  for (const auto& [split, n] : r.per_split)
    std::printf("  split %s: %zu views\n", split.c_str(), n);
  for (const auto& [p, n] : r.per_predicate) std::printf("  %-13s %zu\n", p.c_str(), n);
  for (const std::string& note : r.notes) std::printf("%s\n", note.c_str());
  return 0;
}

int RunExportGraph(int argc, char** argv) {
  CLI::App app{
      "Write a building's graph for graph tools: NetworkX node-link JSON (networkx."
      "node_link_graph reads it) or Spark-DSG's JSON (Hydra's layered graph, spark_dsg."
      "DynamicSceneGraph.load reads it); a node per building, room, object and camera with "
      "its columns, edges to children and one per stored object or room pair "
      "(docs/EXPORT.md).",
      "sg3d export-graph"};
  std::string db, out, format = "networkx";
  app.add_option("DB", db, "database")->required();
  app.add_option("--out", out, "JSON file to write")->required();
  app.add_option("--format", format, "networkx or spark-dsg")
      ->check(CLI::IsMember({"networkx", "spark-dsg"}))
      ->capture_default_str();
  if (int rc = Parse(app, argc, argv); rc >= 0) return rc;
  const GraphJsonResult r =
      format == "networkx" ? WriteNodeLinkGraph(db, out) : WriteSparkDsgGraph(db, out);
  std::printf("wrote %s: %zu nodes, %zu %s\n", out.c_str(), r.nodes, r.links,
              format == "networkx" ? "links" : "edges");
  return 0;
}

}  // namespace sg3d::cli
