if(NOT TARGET cfn_physics)
  return()
endif()

cfn_host_test(test_physics SOURCES test_quadrotor.cpp LIBS cfn_physics)
# The __dynamic_cast memo comes with cfn_physics, as it does for every program that flies.
cfn_host_test(test_dynamic_cast_memo SOURCES test_dynamic_cast_memo.cpp LIBS cfn_physics ${CMAKE_DL_LIBS})
# So do the small-matrix dgetrf_ and dgetri_, compared here with the system's LAPACK.
cfn_host_test(test_small_lu SOURCES test_small_lu.cpp LIBS cfn_physics ${CMAKE_DL_LIBS})
# The test calls no Simbody; without this the linker would drop Simbody, and with it the LAPACK
# the test compares against.
target_link_options(test_small_lu PRIVATE "LINKER:--no-as-needed")

# Integration error of the physics step vs. step size and method (numbers in docs/physics.md).
add_executable(physics_convergence physics_convergence.cpp)
target_link_libraries(physics_convergence PRIVATE cfn_physics)
target_compile_options(physics_convergence PRIVATE ${CFN_HOST_WARNINGS})

# Simulated seconds per wall second of the physics alone (not a test).
add_executable(bench_physics bench_physics.cpp)
target_link_libraries(bench_physics PRIVATE cfn_physics benchmark::benchmark)
target_compile_options(bench_physics PRIVATE ${CFN_HOST_WARNINGS})
