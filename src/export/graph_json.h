// A building's graph for graph tools (docs/EXPORT.md, "The graph itself"): NetworkX's
// node-link JSON, as networkx.node_link_graph reads it, or Spark-DSG's JSON (Hydra's layered
// scene graph), as spark_dsg::DynamicSceneGraph::load reads it.
#pragma once

#include <string>

namespace sg3d {

struct GraphJsonResult {
  size_t nodes = 0, links = 0;
};

// Writes the database's graph to `out_path` (whole: a temporary name, renamed): one node per
// building, floor, room, object and camera ("object:12"), with every non-NULL column of its row
// and its `layer`; directed links from each node to its children (`kind` "parent": building →
// floor → room → object and camera; a node without a parent of a layer hangs from the one above)
// and one link per stored pair (`kind` "object_pair" or "room_pair", a → b with a < b, the pair
// table's columns). Fails naming the database.
GraphJsonResult WriteNodeLinkGraph(const std::string& db_path, const std::string& out_path);

// The same graph in Spark-DSG's JSON (version 1.1.3 of its layout, project "main"): layers
// OBJECTS (2), ROOMS (4), BUILDINGS (5) and the cameras as AGENTS (layer 2, partition 'a'); node
// ids are Spark-DSG node symbols (the layer's letter O, R, B or a in the top byte, the sg3d id
// below); each node's sg3d columns in its `metadata`; objects by their oriented box, COCO id and
// class, rooms by their box and scene category, both named in the graph's labelspaces; parent
// edges building → room → object and camera, and one edge per stored pair with the pair's
// columns as metadata. Floors, which Spark-DSG has no layer for, are listed in the graph's
// metadata and named by each room's floor_id. Fails naming the database.
GraphJsonResult WriteSparkDsgGraph(const std::string& db_path, const std::string& out_path);

}  // namespace sg3d
