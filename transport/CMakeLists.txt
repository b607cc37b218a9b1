# Host-side CAN transports (udp multicast, socketcan, mem), candump logs, CAN tool library.
# msgpack-cxx: Debian 12 ships it as package "msgpack" / target msgpackc-cxx (which pulls in
# Boost); fall back to the header-only library without Boost when no target is found.
if(TARGET msgpack-cxx)
  set(CFN_MSGPACK_TARGET msgpack-cxx)
else()
  find_package(msgpack-cxx CONFIG QUIET NAMES msgpack-cxx msgpack msgpackc-cxx)
  if(TARGET msgpack-cxx)
    set(CFN_MSGPACK_TARGET msgpack-cxx)
  elseif(TARGET msgpackc-cxx)
    set(CFN_MSGPACK_TARGET msgpackc-cxx)
  else()
    find_path(CFN_MSGPACK_INCLUDE msgpack.hpp REQUIRED)
    add_library(cfn_msgpack_headers INTERFACE)
    target_include_directories(cfn_msgpack_headers INTERFACE ${CFN_MSGPACK_INCLUDE})
    target_compile_definitions(cfn_msgpack_headers INTERFACE MSGPACK_NO_BOOST)
    set(CFN_MSGPACK_TARGET cfn_msgpack_headers)
  endif()
endif()

add_library(cfn_transport STATIC bus.cpp faults.cpp mem_bus.cpp udp_multicast.cpp cannelloni.cpp socketcan.cpp candump.cpp
            can_tools.cpp)
target_include_directories(cfn_transport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(cfn_transport PUBLIC cfn_protocol Threads::Threads PRIVATE ${CFN_MSGPACK_TARGET})
target_compile_options(cfn_transport PRIVATE ${CFN_HOST_WARNINGS})
