# cfn_world: race tracks (cfn-track-1 files), the centerline spline, gates, ground-truth
# waypoints and the referee. Host code: double, heap, exceptions allowed.
add_library(cfn_world STATIC
  track.cpp
  centerline.cpp
  gate.cpp
  waypoints.cpp
  referee.cpp)
target_include_directories(cfn_world PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(cfn_world PUBLIC Eigen3::Eigen PRIVATE nlohmann_json::nlohmann_json)
target_compile_options(cfn_world PRIVATE ${CFN_HOST_WARNINGS})
