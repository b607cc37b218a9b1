cfn_host_test(test_learn_gradients SOURCES test_gradients.cpp LIBS cfn_learn)
cfn_host_test(test_learn_layout SOURCES test_layout.cpp LIBS cfn_learn)
cfn_host_test(test_learn_training SOURCES test_training.cpp LIBS cfn_learn)
cfn_host_test(test_learn_files SOURCES test_files.cpp LIBS cfn_learn)
# Cross-check against the exporter's independent float forward (tools/export), when present.
if(TARGET cfn_export)
  cfn_host_test(test_learn_handoff SOURCES test_handoff.cpp LIBS cfn_learn cfn_export)
endif()
cfn_host_test(test_learn_trajectory_filter SOURCES test_trajectory_filter.cpp LIBS cfn_learn)
