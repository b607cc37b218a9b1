# SIL tests: the frame-level firmware node, and fc_sil over udp in a private network namespace.
cfn_host_test(cfn_fc_node_frames_test SOURCES fc_node_frames_test.cpp LIBS cfn_node cfn_transport)

if(TARGET fc_sil AND TARGET cfn_eval)
  # NETWORK SAFETY: the udp bus only inside a private namespace (netns_run.sh); not discovered.
  add_executable(cfn_sil_udp_test sil_udp_test.cpp)
  target_link_libraries(cfn_sil_udp_test PRIVATE cfn_bridge cfn_eval cfn_sil GTest::gtest_main)
  target_compile_options(cfn_sil_udp_test PRIVATE ${CFN_HOST_WARNINGS})
  target_compile_definitions(cfn_sil_udp_test PRIVATE CFN_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    CFN_FC_SIL="$<TARGET_FILE:fc_sil>" CFN_SIL_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  add_dependencies(cfn_sil_udp_test fc_sil)
  set(_netns ${CMAKE_SOURCE_DIR}/tests/transport/netns_run.sh)
  add_test(NAME sil_udp_race COMMAND ${_netns} $<TARGET_FILE:cfn_sil_udp_test>
           --gtest_filter=SilUdp.FcSil*:SilUdp.Killed*)
  add_test(NAME sil_udp_python_can COMMAND ${_netns} $<TARGET_FILE:cfn_sil_udp_test>
           --gtest_filter=SilUdp.PythonCan*)
  set_tests_properties(sil_udp_race sil_udp_python_can PROPERTIES LABELS "host;netns;sil" TIMEOUT 120)
endif()

# fc_sil's loop (announce, watchdogs, fresh node per run) on the mem bus.
if(TARGET cfn_sil)
  cfn_host_test(cfn_sil_loop_test SOURCES sil_loop_test.cpp LIBS cfn_sil)
endif()

# Run-time weights files (fc_sil / cfn race --perception-model) against the compiled-in weights.
if(TARGET cfn_weights_file AND TARGET cfn_weights)
  cfn_host_test(cfn_weights_file_test SOURCES weights_file_test.cpp LIBS cfn_weights_file cfn_weights cfn_nn)
endif()
