# SIL tests: the frame-level firmware node, and fc_sil over udp in a private network namespace.
cfn_host_test(cfn_fc_node_frames_test SOURCES fc_node_frames_test.cpp LIBS cfn_node cfn_transport)

if(TARGET fc_sil AND TARGET cfn_eval)
  # NETWORK SAFETY: the udp bus only inside a private namespace (netns_run.sh); not discovered.
  add_executable(cfn_sil_udp_test sil_udp_test.cpp)
  target_link_libraries(cfn_sil_udp_test PRIVATE cfn_bridge cfn_eval cfn_sil GTest::gtest_main)
  target_compile_options(cfn_sil_udp_test PRIVATE ${CFN_HOST_WARNINGS})
  target_compile_definitions(cfn_sil_udp_test PRIVATE CFN_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    CFN_FC_SIL="$<TARGET_FILE:fc_sil>" CFN_CLI="$<TARGET_FILE:cfn>" CFN_SIL_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
  add_dependencies(cfn_sil_udp_test fc_sil cfn)
  set(_netns ${CMAKE_SOURCE_DIR}/tests/transport/netns_run.sh)
  add_test(NAME sil_udp_race COMMAND ${_netns} $<TARGET_FILE:cfn_sil_udp_test>
           --gtest_filter=SilUdp.FcSil*:SilUdp.Killed*:SilUdp.Cannelloni*)
  add_test(NAME sil_udp_python_can COMMAND ${_netns} $<TARGET_FILE:cfn_sil_udp_test>
           --gtest_filter=SilUdp.PythonCan*)
  add_test(NAME sil_udp_faults COMMAND ${_netns} $<TARGET_FILE:cfn_sil_udp_test>
           --gtest_filter=SilUdp.OnePercent*:SilUdp.TwoRaces*:SilUdp.HostStopped*)
  set_tests_properties(sil_udp_race sil_udp_python_can sil_udp_faults PROPERTIES LABELS "host;netns;sil" TIMEOUT 120)
endif()

# fc_sil's loop (announce, watchdogs, fresh node per run) on the mem bus.
if(TARGET cfn_sil)
  cfn_host_test(cfn_sil_loop_test SOURCES sil_loop_test.cpp LIBS cfn_sil)
endif()

# libFuzzer target for the frame-level firmware node (clang++, ASan + UBSan on the node, core
# and protocol sources; the generated weights are compiled plainly: they are constant data).
if(NOT CFN_TARGET STREQUAL "cortex-m7")
  find_program(CFN_CLANGXX NAMES clang++ clang++-14)
  if(CFN_CLANGXX)
    set(_root ${CMAKE_SOURCE_DIR})
    file(GLOB_RECURSE _core_sources ${_root}/firmware/core/*.cpp)
    file(GLOB _node_sources ${_root}/firmware/node/*.cpp)
    file(GLOB _weights_sources ${_root}/firmware/weights/*.cpp)
    set(_weights_obj)
    foreach(_w ${_weights_sources})
      get_filename_component(_name ${_w} NAME_WE)
      set(_o ${CMAKE_CURRENT_BINARY_DIR}/fuzz_node_${_name}.o)
      add_custom_command(OUTPUT ${_o}
        COMMAND ${CFN_CLANGXX} -std=c++17 -O0 -I${_root} -c ${_w} -o ${_o}
        DEPENDS ${_w} COMMENT "clang++ ${_name} for cfn_node_fuzz" VERBATIM)
      list(APPEND _weights_obj ${_o})
    endforeach()
    set(_fuzzer ${CMAKE_CURRENT_BINARY_DIR}/cfn_node_fuzz)
    add_custom_command(OUTPUT ${_fuzzer}
      COMMAND ${CFN_CLANGXX} -std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined
              -fno-sanitize-recover=undefined -I${_root}
              ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_node.cpp ${_node_sources} ${_core_sources}
              ${_root}/shared/protocol/cyphal_can.cpp ${_root}/shared/protocol/messages.cpp
              ${_weights_obj} -o ${_fuzzer}
      DEPENDS fuzz_node.cpp ${_node_sources} ${_core_sources} ${_weights_obj}
              ${_root}/shared/protocol/cyphal_can.cpp ${_root}/shared/protocol/messages.cpp
      COMMENT "clang++ libFuzzer target cfn_node_fuzz" VERBATIM)
    add_custom_target(cfn_node_fuzz_target ALL DEPENDS ${_fuzzer} cfn_protocol_fuzz_target)
    # The reassembler target's seed corpus (valid catalog traffic) in the same record format.
    add_test(NAME node_fuzz_frames
      COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1
              sh -c "rm -rf fuzz_work && mkdir fuzz_work && exec \"$0\" -runs=200000 -max_total_time=20 -seed=1 -max_len=4096 fuzz_work \"$1\""
              ${_fuzzer} ${CMAKE_BINARY_DIR}/tests/shared/protocol/fuzz_seeds
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(node_fuzz_frames PROPERTIES LABELS "host;fuzz" TIMEOUT 300)
  endif()
endif()
# Run-time weights files (fc_sil / cfn race --perception-model) against the compiled-in weights.
if(TARGET cfn_weights_file AND TARGET cfn_weights)
  cfn_host_test(cfn_weights_file_test SOURCES weights_file_test.cpp LIBS cfn_weights_file cfn_weights cfn_nn)
endif()
