add_library(sg3d_pipeline STATIC build.cc stage_registry.cc review.cc)
target_link_libraries(sg3d_pipeline PUBLIC sg3d_relations sg3d_attributes sg3d_rooms sg3d_mvc
                      sg3d_aggregate sg3d_detect sg3d_framing sg3d_datasets sg3d_scan sg3d_db
                      PRIVATE nlohmann_json::nlohmann_json)
