# Unit tests of the fixed-point flight-control core (host GoogleTest and, through cfn_unit_test,
# the Cortex-M7 under QEMU). The test tree mirrors firmware/core/.
cfn_unit_test(core_fixed_test SOURCES math/test_fixed.cpp LIBS cfn_core)
cfn_unit_test(core_scalar_test SOURCES math/test_scalar.cpp LIBS cfn_core)
cfn_unit_test(core_quat_test SOURCES math/test_quat.cpp LIBS cfn_core)
cfn_unit_test(core_pid_test SOURCES control/test_pid.cpp LIBS cfn_core)
cfn_unit_test(core_mixer_test SOURCES control/test_mixer.cpp LIBS cfn_core)
cfn_unit_test(core_attitude_test SOURCES control/test_attitude.cpp LIBS cfn_core)
