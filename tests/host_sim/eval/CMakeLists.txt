# The training pipeline: dataset recording from races, and the smoke test fly -> record ->
# train -> save/load -> quantize -> export -> firmware kernels bit-exact with the reference.
if(TARGET cfn_eval AND TARGET cfn_learn AND TARGET cfn_export AND TARGET cfn_nn)
  cfn_host_test(eval_dataset_recorder_test SOURCES test_dataset_recorder.cpp LIBS cfn_eval cfn_learn cfn_export)
  cfn_host_test(eval_perturbed_view_test SOURCES test_perturbed_view.cpp LIBS cfn_eval)
  cfn_host_test(eval_training_pipeline_test SOURCES test_training_pipeline.cpp
                LIBS cfn_eval cfn_learn cfn_export cfn_nn)
  target_compile_definitions(eval_training_pipeline_test PRIVATE CFN_CXX_COMPILER="${CMAKE_CXX_COMPILER}")
endif()

# The race runner end to end: determinism, its outputs, the pilots' character.
if(TARGET cfn_eval)
  cfn_host_test(eval_race_test SOURCES test_race.cpp LIBS cfn_eval)
endif()

# The episode's leave-the-track rules; the online CFN learner (determinism, loss, int8 flight).
if(TARGET cfn_eval AND TARGET cfn_export)
  cfn_host_test(eval_episode_test SOURCES test_episode.cpp LIBS cfn_eval)
  cfn_host_test(eval_cfn_learner_test SOURCES test_cfn_learner.cpp LIBS cfn_eval cfn_export cfn_nn)
endif()
# The reference lap (time-optimal speed profile) on analytic cases.
if(TARGET cfn_eval)
  cfn_host_test(eval_reference_lap_test SOURCES test_reference_lap.cpp LIBS cfn_eval)
endif()
if(TARGET cfn_eval)
  cfn_host_test(eval_trajectory_plot_test SOURCES test_trajectory_plot.cpp LIBS cfn_eval)
endif()
if(TARGET cfn_eval)
  cfn_host_test(eval_table_test SOURCES test_eval_table.cpp LIBS cfn_eval)
endif()
if(TARGET cfn_eval AND TARGET cfn_export)
  cfn_host_test(eval_end2end_test SOURCES test_end2end.cpp LIBS cfn_eval cfn_export cfn_learn)
endif()
# The core's failsafe in closed loop with the simulated quad (IMU / estimate lost in flight).
if(TARGET cfn_physics AND TARGET cfn_bridge)
  cfn_host_test(eval_failsafe_closed_loop_test SOURCES test_failsafe_closed_loop.cpp
                LIBS cfn_core cfn_physics cfn_bridge)
endif()
if(TARGET cfn_eval)
  # Job grids for clusters: shares, job files, merges that refuse missing or duplicated shards.
  cfn_host_test(eval_job_file_test SOURCES test_job_file.cpp LIBS cfn_eval)
  # Pilot gain files: parsing, refusals, and a retuned PID2 flown as an eval policy.
  cfn_host_test(eval_pilot_gains_test SOURCES test_pilot_gains.cpp LIBS cfn_eval)
  # Noise on ground-truth waypoints: the process's statistics and an episode flying on it.
  cfn_host_test(eval_waypoint_noise_test SOURCES test_waypoint_noise.cpp LIBS cfn_eval)
  # Gate attempts read back from flight logs (cfn eval attempts).
  cfn_host_test(eval_gate_attempts_test SOURCES test_gate_attempts.cpp LIBS cfn_eval)
  # A perception flight's frames flown on ground truth (--truth-when), and the control.
  cfn_host_test(eval_truth_when_test SOURCES test_truth_when.cpp LIBS cfn_eval)
  # A float perception network on the host (--host-perception), any architecture the trainer has.
  cfn_host_test(eval_host_perception_test SOURCES test_host_perception.cpp LIBS cfn_eval)
endif()
