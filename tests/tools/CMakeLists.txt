# Tests of the host tools; each tools/ area owns a folder here.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/export/CMakeLists.txt)
  add_subdirectory(export)
endif()

# cfn eval / cfn learn shards and merges, without a cluster (make test-slurm runs them on Slurm).
if(TARGET cfn)
  add_test(NAME cfn_shards COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cfn/shards_test.sh $<TARGET_FILE:cfn> ${CMAKE_SOURCE_DIR})
  # cfn end2end record's frames are the channel the policy flies with (the shipped one by default).
  add_test(NAME cfn_end2end_camera COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cfn/end2end_camera_test.sh $<TARGET_FILE:cfn> ${CMAKE_SOURCE_DIR})
  # cfn learn refuses --average-decay without --average-out and the other way round.
  add_test(NAME cfn_learn_average_options COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cfn/learn_average_options_test.sh $<TARGET_FILE:cfn> ${CMAKE_SOURCE_DIR})
  # cfn train refuses a dataset named twice in --data or --val-data.
  add_test(NAME cfn_train_data_twice COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cfn/train_data_twice_test.sh $<TARGET_FILE:cfn> ${CMAKE_SOURCE_DIR})
  # cfn train --loss-weights: weighted L2, per output or per waypoint; bad weights refused.
  add_test(NAME cfn_train_loss_weights COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cfn/train_loss_weights_test.sh $<TARGET_FILE:cfn> ${CMAKE_SOURCE_DIR})
  # firmware/weights is the export of the committed model and calibration files.
  add_test(NAME cfn_shipped_weights COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cfn/shipped_weights_test.sh $<TARGET_FILE:cfn> ${CMAKE_SOURCE_DIR})
  # cfn debias removes the mean signed waypoint error on the frames it is given.
  add_test(NAME cfn_debias COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cfn/debias_test.sh $<TARGET_FILE:cfn> ${CMAKE_SOURCE_DIR})
  # cfn average writes the mean of model files and refuses what it cannot average.
  add_test(NAME cfn_average COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cfn/average_test.sh $<TARGET_FILE:cfn> ${CMAKE_SOURCE_DIR})
  # cfn dataset --cfn-model flies the given CFN (the race's flight with that file).
  add_test(NAME cfn_dataset_cfn_model COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cfn/dataset_cfn_model_test.sh $<TARGET_FILE:cfn> ${CMAKE_SOURCE_DIR})
  add_test(NAME cfn_dataset_pilot_gains COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cfn/dataset_pilot_gains_test.sh $<TARGET_FILE:cfn> ${CMAKE_SOURCE_DIR})
  add_test(NAME cfn_eval_diagnostics COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cfn/eval_diagnostics_test.sh $<TARGET_FILE:cfn> ${CMAKE_SOURCE_DIR})
  # The longest tests start first: a fresh build has no timing history, so ctest would start
  # them in file order and the last of them (cfn_eval_diagnostics, about 3 minutes under ASan)
  # ran alone at the end of the suite. The costs are their seconds under ASan (2026-12-24).
  set_tests_properties(cfn_eval_diagnostics PROPERTIES COST 185)
  set_tests_properties(cfn_debias PROPERTIES COST 40)
  set_tests_properties(cfn_shards PROPERTIES COST 35)
endif()

# tools/train_perception.sh runs the recipe docs/training.md lists (the seeds' loss weights, the mean, the offset).
add_test(NAME train_perception_recipe COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cfn/train_perception_recipe_test.sh ${CMAKE_SOURCE_DIR})
# tools/analysis: the seed-table scripts the docs' results come from.
add_test(NAME analysis_pair_seed_groups COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/analysis/pair_seed_groups_test.sh ${CMAKE_SOURCE_DIR})
