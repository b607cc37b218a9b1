if(NOT TARGET cfn_render)
  return()
endif()
cfn_host_test(test_render_camera SOURCES test_camera.cpp LIBS cfn_render cfn_eval)  # cfn_eval: fnv1a
cfn_host_test(test_render_conditions SOURCES test_conditions.cpp LIBS cfn_render)
cfn_host_test(test_render_downsample SOURCES test_downsample.cpp LIBS cfn_render)
cfn_host_test(test_ground_warp SOURCES test_ground_warp.cpp LIBS cfn_render)
cfn_host_test(test_render_polygon_fill SOURCES test_polygon_fill.cpp LIBS cfn_render)

# Frames per second of the camera (gray 64x48, colour 320x240); a benchmark, not a test.
add_executable(bench_render bench_render.cpp)
target_link_libraries(bench_render PRIVATE cfn_render benchmark::benchmark)
target_compile_options(bench_render PRIVATE ${CFN_HOST_WARNINGS})
