# The fixed-point flight-control core: freestanding C++17, built for the host and for the
# Cortex-M7 (see docs/firmware-core.md).
add_library(cfn_core STATIC
  math/scalar.cpp
  math/quat.cpp
  control/pid.cpp
  control/mixer.cpp
  control/attitude.cpp
  pilot/racing_pilot.cpp
  pilot/pilot_table.cpp
  pilot/waypoint_filter.cpp
  fc/flight_controller.cpp)
# Include root is the repository, so includes read "firmware/core/math/fixed.hpp".
get_filename_component(CFN_CORE_INCLUDE_ROOT ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)
target_include_directories(cfn_core PUBLIC ${CFN_CORE_INCLUDE_ROOT})
cfn_firmware_target(cfn_core)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/nn/CMakeLists.txt AND NOT CFN_CORE_WITHOUT_NN)
  add_subdirectory(nn)
endif()
