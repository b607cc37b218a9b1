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
