# Host-side dependencies, found once for every host folder.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(Simbody QUIET)
find_package(OpenCV QUIET COMPONENTS core imgproc imgcodecs)
find_package(msgpack-cxx QUIET)
include(GoogleTest)

set(CFN_HOST_WARNINGS -Wall -Wextra)

# cfn_host_test(<name> SOURCES ... LIBS ...): one GoogleTest executable, registered with CTest.
function(cfn_host_test name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${ARG_SOURCES})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main GTest::gmock)
  target_compile_options(${name} PRIVATE ${CFN_HOST_WARNINGS})
  target_compile_definitions(${name} PRIVATE CFN_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS host)
endfunction()
