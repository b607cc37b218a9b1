# The flight controller's bus node: messages <-> core step, and the networks it flies with
# (firmware rules).
add_library(cfn_node STATIC fc_node.cpp fc_node_frames.cpp network_pilots.cpp)
target_link_libraries(cfn_node PUBLIC cfn_core cfn_protocol cfn_nn cfn_weights)
cfn_firmware_target(cfn_node)
