# int8 inference kernels and the static arena (freestanding: firmware rules apply).
add_library(cfn_nn STATIC kernels.cpp network.cpp)
target_include_directories(cfn_nn PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(cfn_nn PUBLIC cfn_shared)
cfn_firmware_target(cfn_nn)

# The generated weights live in firmware/weights (not under firmware/core); nothing else adds
# that folder, so the nn library that consumes them does.
if(EXISTS ${CMAKE_SOURCE_DIR}/firmware/weights/CMakeLists.txt)
  add_subdirectory(${CMAKE_SOURCE_DIR}/firmware/weights ${CMAKE_BINARY_DIR}/firmware/weights)
endif()

# The kernels are the hot loop of the flight image: on the target they are built at -O2 (the
# level a flight image uses for them) whatever the build type (MinSizeRel elsewhere).
if(CFN_TARGET STREQUAL "cortex-m7")
  set_source_files_properties(kernels.cpp PROPERTIES COMPILE_OPTIONS "-O2")
endif()
