# Host transports, candump logs and the CAN tools' library.
cfn_host_test(cfn_transport_test
  SOURCES mem_bus_test.cpp candump_test.cpp socketcan_test.cpp bus_spec_test.cpp can_tools_test.cpp
          cannelloni_test.cpp
  LIBS cfn_transport)
# bus_spec_test.cpp uses msgpack directly to inspect the datagrams.
foreach(lib msgpack-cxx msgpackc-cxx cfn_msgpack_headers)
  if(TARGET ${lib})
    target_link_libraries(cfn_transport_test PRIVATE ${lib})
    break()
  endif()
endforeach()

# The udp transport only ever runs inside a private network namespace with nothing but
# loopback (NETWORK SAFETY): these tests are registered through netns_run.sh, not discovered.
add_executable(cfn_transport_udp_test udp_test.cpp)
target_link_libraries(cfn_transport_udp_test PRIVATE cfn_transport GTest::gtest_main)
target_compile_options(cfn_transport_udp_test PRIVATE ${CFN_HOST_WARNINGS})
target_compile_definitions(cfn_transport_udp_test PRIVATE
  CFN_TRANSPORT_TEST_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
foreach(lib msgpack-cxx msgpackc-cxx cfn_msgpack_headers)
  if(TARGET ${lib})
    target_link_libraries(cfn_transport_udp_test PRIVATE ${lib})
    break()
  endif()
endforeach()
set(_netns ${CMAKE_CURRENT_SOURCE_DIR}/netns_run.sh)
add_test(NAME transport_udp_loopback
  COMMAND ${_netns} $<TARGET_FILE:cfn_transport_udp_test> --gtest_filter=-*PythonCan*)
add_test(NAME transport_udp_python_can
  COMMAND ${_netns} $<TARGET_FILE:cfn_transport_udp_test> --gtest_filter=*PythonCan*)
set_tests_properties(transport_udp_loopback transport_udp_python_can PROPERTIES
  LABELS "host;netns" TIMEOUT 60)

# libFuzzer target for the candump reader and the msgpack datagram decoder (clang++, ASan +
# UBSan, built from the transport sources directly, as tests/shared/protocol does).
if(NOT CFN_TARGET STREQUAL "cortex-m7")
  find_program(CFN_CLANGXX NAMES clang++ clang++-14)
  if(CFN_CLANGXX)
    set(_root ${CMAKE_SOURCE_DIR})
    file(GLOB _transport_sources ${_root}/transport/*.cpp)
    set(_fuzzer ${CMAKE_CURRENT_BINARY_DIR}/cfn_transport_fuzz)
    add_custom_command(OUTPUT ${_fuzzer}
      COMMAND ${CFN_CLANGXX} -std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined
              -fno-sanitize-recover=undefined -DMSGPACK_NO_BOOST -I${_root}
              ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_transport.cpp ${_transport_sources}
              ${_root}/shared/protocol/cyphal_can.cpp ${_root}/shared/protocol/messages.cpp
              ${_root}/shared/protocol/bus_load.cpp -lpthread -o ${_fuzzer}
      DEPENDS fuzz_transport.cpp ${_transport_sources}
      COMMENT "clang++ libFuzzer target cfn_transport_fuzz" VERBATIM)
    add_custom_target(cfn_transport_fuzz_target ALL DEPENDS ${_fuzzer})
    # Seeded and bounded (inputs and seconds); -malloc_limit_mb fails any single allocation
    # over 64 MiB, so an unbounded decoder is caught, not just a crash. fuzz_seeds/ holds one
    # valid input per decoder (byte 0 picks it), read-only, so each starts from a datagram it
    # accepts: the round-trip checks then run from the first inputs, not after a lucky find.
    add_test(NAME transport_fuzz_decoders
      COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1
              sh -c "rm -rf fuzz_work && mkdir fuzz_work && exec \"$0\" -runs=300000 -max_total_time=20 -seed=1 -max_len=2048 -malloc_limit_mb=64 fuzz_work \"$1\""
              ${_fuzzer} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_seeds
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(transport_fuzz_decoders PROPERTIES LABELS "host;fuzz" TIMEOUT 300)
  endif()
endif()
