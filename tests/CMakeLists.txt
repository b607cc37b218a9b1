# The test tree mirrors the source tree; each folder owns its CMakeLists.txt.
if(CFN_TARGET STREQUAL "cortex-m7")
  set(CFN_TEST_DIRS firmware/core firmware/node shared toolchain)   # freestanding tests only, run under QEMU
else()
  set(CFN_TEST_DIRS firmware/core firmware/node shared transport host_sim/world host_sim/physics
      host_sim/render host_sim/learn host_sim/bridge host_sim/eval firmware/platform/posix
      tools sil)
endif()
foreach(dir ${CFN_TEST_DIRS})
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
