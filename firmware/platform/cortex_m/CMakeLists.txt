# Cortex-M7 platform (QEMU mps2-an500): startup, semihosting, and the firmware image fc_image.

set(CFN_CORTEX_M_C_WARNINGS -Wall -Wextra -Wpedantic -Wconversion -Wshadow -Werror)

# Reset handler, vector table and semihosting: part of every image. An OBJECT library so the
# vector table is always linked (nothing references it by name).
add_library(cfn_cortex_m_startup OBJECT startup_mps2_an500.c semihosting.c)
target_include_directories(cfn_cortex_m_startup PUBLIC ${CMAKE_SOURCE_DIR})
target_compile_options(cfn_cortex_m_startup PRIVATE ${CFN_CORTEX_M_C_WARNINGS} -ffreestanding)

# What test images add on top: newlib system calls and the gtest_lite output sink.
add_library(cfn_cortex_m_test_support OBJECT newlib_syscalls.c gtest_lite_output.c)
target_include_directories(cfn_cortex_m_test_support PUBLIC ${CMAKE_SOURCE_DIR})
target_compile_options(cfn_cortex_m_test_support PRIVATE ${CFN_CORTEX_M_C_WARNINGS})

# The firmware image whose size the link check reports (tests/toolchain). Without newlib
# system calls: if the core needed the heap or stdio, this image would not even link.
set(CFN_CORE_LIBRARIES cfn_core)
if(TARGET cfn_nn)
  list(APPEND CFN_CORE_LIBRARIES cfn_nn)
endif()
set(CFN_CORE_LIBRARIES ${CFN_CORE_LIBRARIES} PARENT_SCOPE)
add_executable(fc_image fc_image_main.cpp)
cfn_firmware_target(fc_image)
cfn_cortex_m7_image(fc_image)
if(EXISTS ${CMAKE_SOURCE_DIR}/firmware/core/fc/flight_controller.hpp)
  # main() steps the FlightController: --gc-sections keeps what a real step reaches.
  target_link_libraries(fc_image PRIVATE ${CFN_CORE_LIBRARIES})
else()
  # No FlightController yet: keep every object of the core's static libraries so the figures
  # cover the whole core. CMake 3.25 predefines WHOLE_ARCHIVE only for hosted platforms.
  set(CMAKE_LINK_LIBRARY_USING_WHOLE_ARCHIVE
      "LINKER:--whole-archive" "<LINK_ITEM>" "LINKER:--no-whole-archive")
  set(CMAKE_LINK_LIBRARY_USING_WHOLE_ARCHIVE_SUPPORTED TRUE)
  foreach(lib ${CFN_CORE_LIBRARIES})
    get_target_property(type ${lib} TYPE)
    if(type STREQUAL "STATIC_LIBRARY")
      target_link_libraries(fc_image PRIVATE "$<LINK_LIBRARY:WHOLE_ARCHIVE,${lib}>")
    else()
      target_link_libraries(fc_image PRIVATE ${lib})
    endif()
  endforeach()
  target_link_options(fc_image PRIVATE -Wl,--no-gc-sections)
endif()

# fc_image must boot, step and exit 0 under QEMU too.
add_test(NAME fc_image_boots COMMAND ${CFN_QEMU_RUN_IMAGE} $<TARGET_FILE:fc_image>)
set_tests_properties(fc_image_boots PROPERTIES TIMEOUT ${CFN_TARGET_TEST_TIMEOUT} LABELS "qemu")

# The whole node (core, node, both networks) on the STM32H743's real memory map: the link check
# prints its flash and RAM (tests/toolchain: link_check_node_stm32h743) and the link itself
# fails when a region overflows. Linked only: QEMU has no STM32H7 machine.
set(CFN_STM32H743_LINKER_SCRIPT ${CMAKE_SOURCE_DIR}/toolchain/stm32h743.ld)
add_executable(node_image_stm32h743 node_image_main.cpp)
cfn_firmware_target(node_image_stm32h743)
target_link_libraries(node_image_stm32h743 PRIVATE cfn_cortex_m_startup cfn_node)
target_link_options(node_image_stm32h743 PRIVATE
  -T${CFN_STM32H743_LINKER_SCRIPT} -Wl,-Map=$<TARGET_FILE:node_image_stm32h743>.map)
set_target_properties(node_image_stm32h743 PROPERTIES SUFFIX ".elf" LINK_DEPENDS ${CFN_STM32H743_LINKER_SCRIPT})
