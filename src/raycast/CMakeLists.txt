add_library(sg3d_raycast STATIC raycast_scene.cc)
target_link_libraries(sg3d_raycast PUBLIC sg3d_geometry PRIVATE embree TBB::tbb)
