# Generated weights (never hand-edited: `cfn export --net perception|cfn ... --out firmware/weights`).
# Freestanding: the firmware rules apply. Each header static_asserts its shapes against
# shared/nn/network_spec.hpp, so a stale export does not build.
set(CFN_WEIGHTS_SOURCES "")
foreach(net perception cfn)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${net}_weights.cpp)
    list(APPEND CFN_WEIGHTS_SOURCES ${net}_weights.cpp)
  endif()
endforeach()
if(CFN_WEIGHTS_SOURCES)
  add_library(cfn_weights STATIC ${CFN_WEIGHTS_SOURCES})
  target_include_directories(cfn_weights PUBLIC ${CMAKE_SOURCE_DIR})
  target_link_libraries(cfn_weights PUBLIC cfn_nn)
  cfn_firmware_target(cfn_weights)
endif()
