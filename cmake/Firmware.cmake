# Rules for code that must run on the flight controller (firmware/core, shared/):
# freestanding C++17, no exceptions, no RTTI, no heap, no floating point, warnings are errors.
set(CFN_FIRMWARE_WARNINGS
  -Wall -Wextra -Wpedantic -Wconversion -Wsign-conversion -Wshadow -Wdouble-promotion
  -Wcast-align -Wswitch-enum -Wundef -Wmissing-declarations -Werror)
set(CFN_FIRMWARE_FLAGS -fno-exceptions -fno-rtti -fno-threadsafe-statics)

# cfn_firmware_target(<target>): apply the firmware rules to a library of the core.
function(cfn_firmware_target target)
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "INTERFACE_LIBRARY")
    return()
  endif()
  target_compile_options(${target} PRIVATE ${CFN_FIRMWARE_WARNINGS} ${CFN_FIRMWARE_FLAGS})
  if(CFN_TARGET STREQUAL "cortex-m7")
    target_compile_options(${target} PRIVATE -ffreestanding)
  endif()
endfunction()

# cfn_unit_test(<name> SOURCES ... LIBS ...): a unit test of freestanding code.
# The same sources run twice: on the host as a GoogleTest executable, and on the Cortex-M7
# target under QEMU with the small GoogleTest-compatible runner in tests/support/gtest_lite
# (the cortex-m7 branch is defined in toolchain/CortexM7Test.cmake). Test sources therefore
# keep to the subset that runner implements (see its header).
function(cfn_unit_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  if(CFN_TARGET STREQUAL "cortex-m7")
    cfn_target_test(${name} SOURCES ${ARG_SOURCES} LIBS ${ARG_LIBS})
  else()
    add_executable(${name} ${ARG_SOURCES})
    target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main)
    target_compile_options(${name} PRIVATE -Wall -Wextra)
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "host;unit")
  endif()
endfunction()
