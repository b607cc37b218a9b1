# The firmware node with its networks (host and QEMU).
cfn_unit_test(node_networks_test SOURCES fc_node_networks_test.cpp LIBS cfn_node)
