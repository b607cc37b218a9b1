# Race runner, flight logs, trajectory plots, result tables.
add_library(cfn_eval STATIC race.cpp episode.cpp cfn_learner.cpp flight_log.cpp progress.cpp trajectory_plot.cpp scene.cpp
            reference_lap.cpp policy.cpp eval_table.cpp eval_grid.cpp job_file.cpp learn_sweep.cpp end2end_recorder.cpp
            dataset_recorder.cpp perturbed_view.cpp pilot_gains.cpp waypoint_noise.cpp gate_attempts.cpp)
target_include_directories(cfn_eval PUBLIC ${CMAKE_SOURCE_DIR})
target_link_libraries(cfn_eval PUBLIC cfn_bridge cfn_world cfn_physics cfn_render cfn_learn cfn_export
                      Eigen3::Eigen opencv_core opencv_imgproc opencv_imgcodecs)
target_compile_options(cfn_eval PRIVATE ${CFN_HOST_WARNINGS})

# bench_race: simulator real-time factors (a benchmark, not a test).
add_executable(bench_race bench_race.cpp)
target_link_libraries(bench_race PRIVATE cfn_eval benchmark::benchmark)
target_compile_definitions(bench_race PRIVATE CFN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
