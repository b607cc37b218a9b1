# Host side of int8 inference: float forward, post-training quantizer, C-array exporter,
# golden vectors and the integer reference the firmware kernels must match bit for bit.
add_library(cfn_export STATIC float_forward.cpp quantizer.cpp int8_reference.cpp random_model.cpp
            exporter.cpp golden.cpp)
target_include_directories(cfn_export PUBLIC ${CMAKE_SOURCE_DIR})
# cfn_nn only for its constants (format version, shape types); the reference shares no code.
target_link_libraries(cfn_export PUBLIC cfn_shared cfn_nn)
target_compile_options(cfn_export PRIVATE ${CFN_HOST_WARNINGS})

# Host timing of the firmware int8 kernels against the plain float forward (not a test).
if(TARGET cfn_weights AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench_nn.cpp)
  add_executable(bench_nn bench_nn.cpp)
  target_link_libraries(bench_nn PRIVATE cfn_export cfn_nn cfn_weights benchmark::benchmark)
  target_compile_options(bench_nn PRIVATE ${CFN_HOST_WARNINGS})
endif()
