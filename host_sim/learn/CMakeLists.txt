# cfn_learn: float training on the host (Eigen, single-threaded so results depend only on seeds).
add_library(cfn_learn STATIC
  model.cpp loss.cpp adam.cpp binary_io.cpp model_file.cpp dataset.cpp trainer.cpp trajectory_filter.cpp
  perception_network.cpp)
target_include_directories(cfn_learn PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(cfn_learn PUBLIC Eigen3::Eigen cfn_shared)
target_compile_options(cfn_learn PRIVATE ${CFN_HOST_WARNINGS})
# Single-threaded by default: the training budget on the 2-core machines is one core (the other
# flies or records), and one thread gives the same weights whatever the machine's core count.
# Opt-in CFN_LEARN_THREADS: Eigen's OpenMP GEMMs (OMP_NUM_THREADS threads); deterministic for a
# given thread count, since each output block is summed by one thread in a fixed order, but
# the weights then depend on that count. Measured in docs/training.md ("Training speed").
option(CFN_LEARN_THREADS "let Eigen spread cfn_learn's GEMMs over OpenMP threads" OFF)
if(CFN_LEARN_THREADS)
  find_package(OpenMP REQUIRED)
  target_link_libraries(cfn_learn PUBLIC OpenMP::OpenMP_CXX)
else()
  target_compile_definitions(cfn_learn PUBLIC EIGEN_DONT_PARALLELIZE)
endif()
# CFN_NATIVE_LEARN (top-level CMakeLists.txt) builds the host code for this machine's CPU, the
# trainer's 1.9x (docs/training.md, "Training speed").

# Throughput of the perception net (not a test): samples/s for training steps and inference.
add_executable(bench_learn bench_learn.cpp)
target_link_libraries(bench_learn PRIVATE cfn_learn benchmark::benchmark)
target_compile_options(bench_learn PRIVATE ${CFN_HOST_WARNINGS})
