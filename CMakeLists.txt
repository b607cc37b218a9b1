cmake_minimum_required(VERSION 3.25)
project(cfn_racing VERSION 0.1.0 LANGUAGES C CXX ASM)

# Two worlds share this tree:
#  - CFN_TARGET=host      : firmware core + shared (freestanding rules) and the host simulator.
#  - CFN_TARGET=cortex-m7 : only the freestanding parts, cross-compiled, tested under QEMU.
set(CFN_TARGET "host" CACHE STRING "host or cortex-m7")
set_property(CACHE CFN_TARGET PROPERTY STRINGS host cortex-m7)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(CFN_ASAN "This build runs under AddressSanitizer and UBSan" OFF)
enable_testing()
if(NOT CFN_TARGET STREQUAL "cortex-m7")
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
include(cmake/Firmware.cmake)

# Freestanding parts: built for both targets.
add_subdirectory(shared)
add_subdirectory(firmware/core)
add_subdirectory(firmware/node)

if(CFN_TARGET STREQUAL "cortex-m7")
  include(toolchain/CortexM7Test.cmake)
  add_subdirectory(firmware/platform/cortex_m)
  add_subdirectory(tools/bench_m7)
  add_subdirectory(tests)
else()
  include(cmake/Host.cmake)
  # Opt-in: the host code for this machine's CPU (AVX2/AVX-512): the trainer is 1.9x faster per
  # step (docs/training.md), but the float results, and so trained weights, then differ from a
  # generic build and between CPUs (deterministic on one machine). Off by default, so `make
  # train` gives the same weights everywhere. All of the host code, not only cfn_learn: Eigen
  # objects cross library boundaries, and translation units built for different vector widths
  # disagree on them (a cfn_learn-only -march=native corrupted the heap at the end of cfn train).
  option(CFN_NATIVE_LEARN "compile the host code with -march=native (faster training, machine-specific results)" OFF)
  if(CFN_NATIVE_LEARN)
    add_compile_options(-march=native)
  endif()
  foreach(dir transport host_sim/world host_sim/physics host_sim/render host_sim/learn
              host_sim/bridge host_sim/eval firmware/platform/posix tools)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
      add_subdirectory(${dir})
    endif()
  endforeach()
  add_subdirectory(tests)
endif()
