add_library(sg3d_attributes STATIC shape.cc attributes_stage.cc)
target_link_libraries(sg3d_attributes PUBLIC sg3d_db sg3d_geometry
                      PRIVATE CGAL::CGAL TBB::tbb nlohmann_json::nlohmann_json)
sg3d_embed_sql(TARGET sg3d_attributes HEADER attributes_sql FILES attributes.sql)
