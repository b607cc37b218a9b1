cfn_host_test(world_track_loader_test SOURCES track_loader_test.cpp
              LIBS cfn_world nlohmann_json::nlohmann_json)
cfn_host_test(world_centerline_test SOURCES centerline_test.cpp LIBS cfn_world)
cfn_host_test(world_gate_test SOURCES gate_test.cpp LIBS cfn_world)
cfn_host_test(world_referee_test SOURCES referee_test.cpp LIBS cfn_world)
cfn_host_test(world_waypoints_test SOURCES waypoints_test.cpp LIBS cfn_world)
cfn_host_test(world_track_design_test SOURCES track_design_test.cpp LIBS cfn_world)
