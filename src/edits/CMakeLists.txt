# People's edits (docs/ARCHITECTURE.md, "People's changes"): sg3d set and its undo (edit.cc),
# merges (merge.cc), splits (split.cc, which casts the panoramas again) and what a rerun carries
# to its new nodes (carry.cc). Above db and raycast, below the stages that make nodes.
add_library(sg3d_edits STATIC edit.cc merge.cc split.cc reshape.cc carry.cc)
target_link_libraries(sg3d_edits PUBLIC sg3d_raycast sg3d_db sg3d_geometry sg3d_util
                      PRIVATE nlohmann_json::nlohmann_json)
sg3d_embed_sql(TARGET sg3d_edits HEADER edit_sql FILES edit.sql)
sg3d_embed_sql(TARGET sg3d_edits HEADER merge_sql FILES merge.sql)
sg3d_embed_sql(TARGET sg3d_edits HEADER split_sql FILES split.sql)
sg3d_embed_sql(TARGET sg3d_edits HEADER carry_sql FILES carry.sql)
sg3d_embed_sql(TARGET sg3d_edits HEADER reshape_sql FILES reshape.sql)
