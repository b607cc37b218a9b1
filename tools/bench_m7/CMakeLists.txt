# bench_nn_m7 (Cortex-M7 only): instructions per perception frame / per MAC under QEMU -icount.
# Not a test: `cmake --build --preset cortex-m7 --target run_bench_nn_m7` prints the bench lines.
add_executable(bench_nn_m7 bench_nn_m7.cpp)
target_link_libraries(bench_nn_m7 PRIVATE cfn_nn cfn_weights cfn_cortex_m_test_support)
target_compile_options(bench_nn_m7 PRIVATE -Wall -Wextra)
cfn_cortex_m7_image(bench_nn_m7)
add_custom_target(run_bench_nn_m7
  COMMAND ${CFN_QEMU_SYSTEM_ARM} -M mps2-an500 -cpu cortex-m7 -icount shift=0 -nographic -monitor none
          -serial none -semihosting-config enable=on,target=native -kernel $<TARGET_FILE:bench_nn_m7>
  DEPENDS bench_nn_m7 USES_TERMINAL
  COMMENT "bench_nn_m7 under QEMU -icount shift=0")
