add_library(sg3d_geometry STATIC camera.cc depth_mesh.cc floors.cc mesh.cc object_prior.cc structure.cc)
target_link_libraries(sg3d_geometry PUBLIC sg3d_util Eigen3::Eigen)
