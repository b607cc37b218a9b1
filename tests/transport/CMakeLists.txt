# Host transports, candump logs and the CAN tools' library.
cfn_host_test(cfn_transport_test
  SOURCES mem_bus_test.cpp candump_test.cpp socketcan_test.cpp bus_spec_test.cpp can_tools_test.cpp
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
