foreach(dir export bench)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# The `cfn` front end: every tools/cfn/*.cpp is linked directly into the executable so that the
# static registrars of each area's subcommands run (see tools/cfn/registry.hpp).
file(GLOB CFN_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cfn/*.cpp)
add_executable(cfn ${CFN_CLI_SOURCES})
target_include_directories(cfn PRIVATE ${CMAKE_SOURCE_DIR})
target_link_libraries(cfn PRIVATE CLI11::CLI11)
target_compile_options(cfn PRIVATE ${CFN_HOST_WARNINGS})
foreach(lib cfn_core cfn_nn cfn_protocol cfn_transport cfn_world cfn_physics cfn_render
            cfn_learn cfn_export cfn_bridge cfn_eval cfn_sil cfn_weights_file)
  if(TARGET ${lib})
    target_link_libraries(cfn PRIVATE ${lib})
  endif()
endforeach()

# `cfn race --sil` starts fc_sil from the same folder: build it with cfn.
if(TARGET fc_sil)
  add_dependencies(cfn fc_sil)
endif()
