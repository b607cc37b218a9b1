# The embedded budget of shared/nn (freestanding: host and, through cfn_unit_test, QEMU).
cfn_unit_test(shared_nn_budget_test SOURCES test_budget.cpp LIBS cfn_shared)
