# The firmware core (placeholder until the core lands).
add_library(cfn_core INTERFACE)
target_include_directories(cfn_core INTERFACE ${CMAKE_SOURCE_DIR})
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/nn/CMakeLists.txt)
  add_subdirectory(nn)
endif()
