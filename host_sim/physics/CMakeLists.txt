# cfn_physics: the Simbody quadrotor. Simbody stays private; the API is Eigen.
if(NOT Simbody_FOUND)
  message(WARNING "Simbody not found: host_sim/physics (cfn_physics) is not built")
  return()
endif()

add_library(cfn_physics STATIC quadrotor.cpp)
# Includes are spelled from the repository root: "host_sim/physics/quadrotor.hpp".
target_include_directories(cfn_physics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../..)
target_link_libraries(cfn_physics PUBLIC Eigen3::Eigen PRIVATE SimTKsimbody SimTKmath SimTKcommon)
target_compile_options(cfn_physics PRIVATE ${CFN_HOST_WARNINGS})
