# The host end of the firmware link over a bus (BusLink) against the firmware loop on mem.
if(TARGET cfn_eval AND TARGET cfn_sil)
  cfn_host_test(cfn_bus_link_test SOURCES bus_link_test.cpp LIBS cfn_bridge cfn_eval cfn_sil)
endif()

# Fault injection (cfn race --inject): parser, decorator, the failsafe in the flight log.
if(TARGET cfn_eval)
  cfn_host_test(cfn_fault_injection_test SOURCES fault_injection_test.cpp LIBS cfn_bridge cfn_eval)
endif()
