# Unit tests of the fixed-point flight-control core (host GoogleTest and, through cfn_unit_test,
# the Cortex-M7 under QEMU). The test tree mirrors firmware/core/.
cfn_unit_test(core_fixed_test SOURCES math/test_fixed.cpp LIBS cfn_core)
cfn_unit_test(core_scalar_test SOURCES math/test_scalar.cpp LIBS cfn_core)
cfn_unit_test(core_quat_test SOURCES math/test_quat.cpp LIBS cfn_core)
cfn_unit_test(core_pid_test SOURCES control/test_pid.cpp LIBS cfn_core)
cfn_unit_test(core_mixer_test SOURCES control/test_mixer.cpp LIBS cfn_core)
cfn_unit_test(core_attitude_test SOURCES control/test_attitude.cpp LIBS cfn_core)
cfn_unit_test(core_pilot_test SOURCES pilot/test_racing_pilot.cpp LIBS cfn_core)
cfn_unit_test(core_waypoint_filter_test SOURCES pilot/test_waypoint_filter.cpp LIBS cfn_core)
cfn_unit_test(core_flight_controller_test SOURCES fc/test_flight_controller.cpp LIBS cfn_core)

# The int8 network kernels have their own owner and tests (CFN_CORE_WITHOUT_NN builds the core
# alone while they are being written).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/nn/CMakeLists.txt AND NOT CFN_CORE_WITHOUT_NN)
  add_subdirectory(nn)
endif()

# ns per FlightController step (host only, not a test).
if(NOT CFN_TARGET STREQUAL "cortex-m7")
  add_executable(bench_core_step bench_core_step.cpp)
  target_link_libraries(bench_core_step PRIVATE cfn_core benchmark::benchmark)
endif()
