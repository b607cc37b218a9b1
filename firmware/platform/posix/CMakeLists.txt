# fc_sil: the firmware node on a host CAN bus (software in the loop), and its loop as a library
# so tests can run it in a thread on the mem bus.
# Run-time weights files (model_blob.hpp) read from disk: fc_sil and `cfn race --perception-model`.
add_library(cfn_weights_file STATIC weights_file.cpp)
target_include_directories(cfn_weights_file PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(cfn_weights_file PUBLIC cfn_nn)
target_compile_options(cfn_weights_file PRIVATE ${CFN_HOST_WARNINGS})

add_library(cfn_sil STATIC sil_loop.cpp replay.cpp)
target_include_directories(cfn_sil PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(cfn_sil PUBLIC cfn_node cfn_transport)
target_compile_options(cfn_sil PRIVATE ${CFN_HOST_WARNINGS})

add_executable(fc_sil fc_sil_main.cpp)
target_link_libraries(fc_sil PRIVATE cfn_sil cfn_weights_file CLI11::CLI11)
target_compile_options(fc_sil PRIVATE ${CFN_HOST_WARNINGS})
# Next to `cfn` (built in <build>/tools), where `cfn race --sil` looks for it.
set_target_properties(fc_sil PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/tools)
