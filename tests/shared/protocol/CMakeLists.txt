# Cyphal/CAN framing, reassembler, codecs and bus load: host and Cortex-M7 (QEMU).
cfn_unit_test(cfn_protocol_test
  SOURCES cyphal_can_test.cpp reassembler_test.cpp messages_test.cpp
  LIBS cfn_protocol)
