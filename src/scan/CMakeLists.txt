add_library(sg3d_scan STATIC image_header.cc ply_io.cc obj_io.cc mesh_io.cc scan.cc room_labels.cc)
target_link_libraries(sg3d_scan PUBLIC sg3d_db sg3d_geometry
                      PRIVATE nlohmann_json::nlohmann_json tinyobjloader::tinyobjloader)
