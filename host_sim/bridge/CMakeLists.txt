# The host end of the firmware link: in-process, and over the bus.
add_library(cfn_bridge STATIC sim_messages.cpp in_process_link.cpp bus_link.cpp fault_injection.cpp)
target_include_directories(cfn_bridge PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(cfn_bridge PUBLIC cfn_node cfn_transport Eigen3::Eigen)
target_compile_options(cfn_bridge PRIVATE ${CFN_HOST_WARNINGS})
