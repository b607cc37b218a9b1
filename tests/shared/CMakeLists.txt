# Tests of shared/ (freestanding code): run on the host and, via cfn_unit_test, under QEMU.
foreach(dir protocol nn)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
