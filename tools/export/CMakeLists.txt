# Host side of int8 inference: float forward, post-training quantizer, C-array exporter,
# golden vectors and the integer reference the firmware kernels must match bit for bit.
add_library(cfn_export STATIC float_forward.cpp quantizer.cpp int8_reference.cpp random_model.cpp
            exporter.cpp golden.cpp)
target_include_directories(cfn_export PUBLIC ${CMAKE_SOURCE_DIR})
# cfn_nn only for its constants (format version, shape types); the reference shares no code.
target_link_libraries(cfn_export PUBLIC cfn_shared cfn_nn)
# The perception golden vectors follow whatever weights are committed (golden.cpp).
target_link_libraries(cfn_export PRIVATE cfn_weights)
target_compile_options(cfn_export PRIVATE ${CFN_HOST_WARNINGS})
# Trained model files are read with host_sim/learn's reader when that library is in the build
# (the float forward and everything else here use only the hand-off struct).
if(TARGET cfn_learn)
  target_link_libraries(cfn_export PRIVATE cfn_learn)
  target_compile_definitions(cfn_export PUBLIC CFN_HAVE_LEARN_MODEL_FILES)
endif()

# Host timing of the firmware int8 kernels against the plain float forward (not a test).
if(TARGET cfn_weights AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/bench_nn.cpp)
  add_executable(bench_nn bench_nn.cpp)
  target_link_libraries(bench_nn PRIVATE cfn_export cfn_nn cfn_weights benchmark::benchmark)
  target_compile_options(bench_nn PRIVATE ${CFN_HOST_WARNINGS})
  if(TARGET cfn_learn)
    target_link_libraries(bench_nn PRIVATE cfn_learn)
    target_compile_definitions(bench_nn PRIVATE CFN_BENCH_WITH_LEARN)
  endif()
endif()
