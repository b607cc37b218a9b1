# cfn_physics: the Simbody quadrotor. Simbody stays private; the API is Eigen.
if(NOT Simbody_FOUND)
  message(WARNING "Simbody not found: host_sim/physics (cfn_physics) is not built")
  return()
endif()

add_library(cfn_physics STATIC quadrotor.cpp dynamic_cast_memo.cpp small_lu.cpp)
# Includes are spelled from the repository root: "host_sim/physics/quadrotor.hpp".
target_include_directories(cfn_physics PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../..)
target_link_libraries(cfn_physics PUBLIC Eigen3::Eigen PRIVATE SimTKsimbody SimTKmath SimTKcommon)
target_compile_options(cfn_physics PRIVATE ${CFN_HOST_WARNINGS})
target_link_libraries(cfn_physics PRIVATE ${CMAKE_DL_LIBS})
# dynamic_cast_memo.cpp defines __dynamic_cast, and small_lu.cpp dgetrf_ and dgetri_, for the
# executables that link this library; nothing of ours names them, so the linker is told to want
# them before it reads the archive.
target_link_options(cfn_physics INTERFACE "LINKER:--undefined=__dynamic_cast" "LINKER:--undefined=dgetrf_"
                    "LINKER:--undefined=dgetri_")
