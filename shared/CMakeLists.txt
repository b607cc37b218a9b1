# Code shared by firmware and host: freestanding, firmware rules apply.
add_library(cfn_shared INTERFACE)
target_include_directories(cfn_shared INTERFACE ${CMAKE_SOURCE_DIR})
foreach(dir protocol nn)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
