# int8 kernels against the host reference's golden vectors (golden/nn_golden.h, regenerated
# and compared by tests/tools/export). Runs on the host and, through cfn_unit_test, on the
# Cortex-M7 under QEMU.
cfn_unit_test(nn_kernels_golden_test SOURCES test_kernels_golden.cpp LIBS cfn_nn)
cfn_unit_test(nn_network_test SOURCES test_network.cpp LIBS cfn_nn)
# The committed perception weights on golden frames (golden/perception_golden.h).
if(TARGET cfn_weights)
  cfn_unit_test(nn_perception_golden_test SOURCES test_perception_golden.cpp LIBS cfn_nn cfn_weights)
endif()
# Random bit-exact sweeps at a CI-budget size, on the host and under QEMU.
cfn_unit_test(nn_random_sweep_test SOURCES test_random_sweep.cpp LIBS cfn_nn)
