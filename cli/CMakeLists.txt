# One file per group of commands (as COLMAP splits exe/); options.cc: what several share.
add_executable(sg3d main.cc options.cc build_commands.cc graph_commands.cc edit_commands.cc
                    export_command.cc demo_command.cc query_commands.cc batch_commands.cc
                    serve_command.cc)
target_link_libraries(sg3d PRIVATE sg3d_serve sg3d_batch sg3d_catalog sg3d_export sg3d_eval sg3d_plot sg3d_query_sql sg3d_pipeline sg3d_synth sg3d_datasets sg3d_scan sg3d_db CLI11::CLI11
                      nlohmann_json::nlohmann_json TBB::tbb)
target_include_directories(sg3d PRIVATE ${PROJECT_SOURCE_DIR})
sg3d_embed_sql(TARGET sg3d HEADER demo_sql FILES demo.sql)
sg3d_embed_sql(TARGET sg3d HEADER show_sql FILES show.sql)
