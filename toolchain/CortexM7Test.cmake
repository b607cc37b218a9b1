# Target test images for the Cortex-M7 build, run under QEMU (see docs/cortex-m7.md).
# Included by the top-level CMakeLists.txt when CFN_TARGET is cortex-m7; cmake/Firmware.cmake's
# cfn_unit_test() forwards to cfn_target_test() there.

find_program(CFN_QEMU_SYSTEM_ARM qemu-system-arm REQUIRED)
set(CFN_CORTEX_M7_LINKER_SCRIPT ${CMAKE_CURRENT_LIST_DIR}/mps2-an500.ld)
# Seconds a target test image may run under QEMU before CTest stops it.
set(CFN_TARGET_TEST_TIMEOUT 120 CACHE STRING "Timeout in seconds of each QEMU test image")
# The command that runs one ELF image; its exit status is the image's semihosting exit code.
set(CFN_QEMU_RUN_IMAGE
    ${CFN_QEMU_SYSTEM_ARM} -M mps2-an500 -cpu cortex-m7 -nographic -monitor none -serial none
    -semihosting-config enable=on,target=native -kernel)

# The GoogleTest-compatible runner's main(); its header is tests/support/gtest_lite/gtest/gtest.h.
add_library(cfn_gtest_lite OBJECT ${CMAKE_SOURCE_DIR}/tests/support/gtest_lite/gtest_lite_main.cpp)
target_include_directories(cfn_gtest_lite PUBLIC ${CMAKE_SOURCE_DIR}/tests/support/gtest_lite)

# cfn_cortex_m7_image(<executable>): link <executable> as a bootable mps2-an500 image: our
# startup code and vector table, the linker script, a map file next to the ELF.
function(cfn_cortex_m7_image target)
  target_link_libraries(${target} PRIVATE cfn_cortex_m_startup)
  target_link_options(${target} PRIVATE
    -T${CFN_CORTEX_M7_LINKER_SCRIPT} -Wl,-Map=$<TARGET_FILE:${target}>.map)
  set_target_properties(${target} PROPERTIES SUFFIX ".elf" LINK_DEPENDS ${CFN_CORTEX_M7_LINKER_SCRIPT})
endfunction()

# cfn_target_test_image(<name> SOURCES ... LIBS ...): build the gtest_lite test image <name>.elf
# without registering a CTest test (for images whose expected outcome is not "exit 0").
function(cfn_target_test_image name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  if(NOT ARG_SOURCES)
    message(FATAL_ERROR "cfn_target_test(${name}): SOURCES is empty")
  endif()
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} cfn_gtest_lite cfn_cortex_m_test_support m)
  target_compile_options(${name} PRIVATE -Wall -Wextra)
  cfn_cortex_m7_image(${name})
endfunction()

# cfn_target_test(<name> SOURCES ... LIBS ...): a GoogleTest-subset test image (gtest_lite) that
# CTest runs under QEMU as test <name>, labels "qemu;unit". It passes when the image exits 0.
function(cfn_target_test name)
  cfn_target_test_image(${name} ${ARGN})
  add_test(NAME ${name} COMMAND ${CFN_QEMU_RUN_IMAGE} $<TARGET_FILE:${name}>)
  set_tests_properties(${name} PROPERTIES TIMEOUT ${CFN_TARGET_TEST_TIMEOUT} LABELS "qemu;unit")
endfunction()
