# bench_sil: the real-time factor over the udp bus against in-process (a benchmark, not a test;
# docs/sil.md). It links the simulator, so it lives with the host tools, not in the firmware's
# platform folder.
if(TARGET cfn_eval AND TARGET fc_sil)
  add_executable(bench_sil bench_sil.cpp)
  target_include_directories(bench_sil PRIVATE ${CMAKE_SOURCE_DIR})
  target_link_libraries(bench_sil PRIVATE cfn_bridge cfn_eval CLI11::CLI11)
  target_compile_options(bench_sil PRIVATE ${CFN_HOST_WARNINGS})
  set_target_properties(bench_sil PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tools)
  add_dependencies(bench_sil fc_sil)
endif()

# bench_udp_roundtrip: one batch-and-answer round trip on the udp bus between two processes,
# without the simulator or the firmware (docs/performance.md, "Over the bus").
add_executable(bench_udp_roundtrip bench_udp_roundtrip.cpp)
target_link_libraries(bench_udp_roundtrip PRIVATE cfn_transport CLI11::CLI11)
target_compile_options(bench_udp_roundtrip PRIVATE ${CFN_HOST_WARNINGS})
set_target_properties(bench_udp_roundtrip PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tools)
