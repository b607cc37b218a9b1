# Cyphal/CAN framing, the message catalog and codecs, the bus-load budget (firmware rules).
add_library(cfn_protocol STATIC cyphal_can.cpp messages.cpp bus_load.cpp)
# The repository root, so includes read "shared/protocol/...".
target_include_directories(cfn_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../..)
cfn_firmware_target(cfn_protocol)
