# cfn_render: the onboard camera, the eight environment conditions, the contact sheet.
if(NOT OpenCV_FOUND)
  message(WARNING "OpenCV not found: cfn_render (host_sim/render) is not built")
  return()
endif()
add_library(cfn_render STATIC
  background.cpp
  camera.cpp
  condition.cpp
  contact_sheet.cpp
  downsample.cpp
  ground_warp.cpp
  polygon_fill.cpp
  scene.cpp)
target_include_directories(cfn_render PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/../.. ${OpenCV_INCLUDE_DIRS})
target_link_libraries(cfn_render PUBLIC Eigen3::Eigen ${OpenCV_LIBS})
target_compile_options(cfn_render PRIVATE ${CFN_HOST_WARNINGS})
