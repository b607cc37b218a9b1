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
# The camera's bytes are pinned (tests and the shipped networks' inputs), and its vector loops
# repeat the scalar loops' IEEE operations in their order. A fused multiply-add rounds once where
# the scalar code rounds twice, and GCC contracts a*b+c by default in C++ wherever the target has
# FMA (an AVX-512 build does): so nothing here is contracted.
target_compile_options(cfn_render PRIVATE -ffp-contract=off)
