// A building's graph for graph tools (docs/EXPORT.md, "The graph itself"): NetworkX's
// node-link JSON, as networkx.node_link_graph reads it.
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

}  // namespace sg3d
