# Tests of the Cortex-M7 target itself (added on CFN_TARGET=cortex-m7 only): the semihosting
# test platform under QEMU, and the link check of the freestanding libraries.

# --- Test platform under QEMU -------------------------------------------------------------------
cfn_target_test(semihosting_smoke_test SOURCES semihosting_smoke_test.cpp)

# A failing EXPECT/ASSERT must make the image exit 1, with reports and the summary line.
cfn_target_test_image(semihosting_failure_image SOURCES semihosting_failure_test.cpp)
set(expected_failure_lines
  "semihosting_failure_test.cpp:[0-9]+: Failure"
  "Expected: \\(three\\) == \\(4\\), actual: 3 vs 4"
  "note 7 -1.5"
  "\\[ FAILED \\] ExpectedFailure.ExpectEqReportsBothValues"
  "\\[ FAILED \\] ExpectedFailure.AssertStopsTheTest"
  "The difference between 1.0 and 1.5 is 0.5, which exceeds 0.25"
  "\\[ OK \\] AfterFailures.RunnerContinuesAndAssertReturnedEarly"
  "actual: 2-byte object <01-AB> vs 2-byte object <01-02>"
  "\\[ FAILED \\] ExpectedFailure.UnprintableValuesShowTheirBytes"
  "1 passed, 4 failed")
string(REPLACE ";" "@@" expected_failure_lines "${expected_failure_lines}")
string(REPLACE ";" "@@" qemu_command "${CFN_QEMU_RUN_IMAGE}")
add_test(NAME semihosting_failure_exits_nonzero
  COMMAND ${CMAKE_COMMAND} -DQEMU_COMMAND=${qemu_command} -DIMAGE=$<TARGET_FILE:semihosting_failure_image>
          -DEXPECT_STATUS=1 -DEXPECT_LINES=${expected_failure_lines}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/run_expect_failure.cmake)
set_tests_properties(semihosting_failure_exits_nonzero PROPERTIES
  TIMEOUT ${CFN_TARGET_TEST_TIMEOUT} LABELS "qemu")

# A fault must end the image with status 3 and name the fault.
cfn_target_test_image(semihosting_fault_image SOURCES semihosting_fault_test.cpp)
add_test(NAME semihosting_fault_exits_3
  COMMAND ${CMAKE_COMMAND} -DQEMU_COMMAND=${qemu_command} -DIMAGE=$<TARGET_FILE:semihosting_fault_image>
          -DEXPECT_STATUS=3 "-DEXPECT_LINES=cortex-m: HardFault"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/run_expect_failure.cmake)
set_tests_properties(semihosting_fault_exits_3 PROPERTIES
  TIMEOUT ${CFN_TARGET_TEST_TIMEOUT} LABELS "qemu")

# --- Link check ------------------------------------------------------------------------------
set(link_check_tools --nm ${CMAKE_NM} --objdump ${CMAKE_OBJDUMP} --size ${CFN_ARM_SIZE})

# Every static or object library defined under <dir> (recursively), for the link check.
function(cfn_collect_freestanding_libraries dir out)
  set(found "")
  get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  foreach(t ${targets})
    get_target_property(type ${t} TYPE)
    if(type STREQUAL "STATIC_LIBRARY")
      list(APPEND found "$<TARGET_FILE:${t}>")
    elseif(type STREQUAL "OBJECT_LIBRARY")
      list(APPEND found "$<TARGET_OBJECTS:${t}>")
    endif()
  endforeach()
  get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  foreach(sub ${subdirs})
    cfn_collect_freestanding_libraries(${sub} sub_found)
    list(APPEND found ${sub_found})
  endforeach()
  set(${out} ${found} PARENT_SCOPE)
endfunction()

# link_check_core: the core's libraries (cfn_core, cfn_nn, any other under firmware/core), the
# firmware's bus node (firmware/node) and the linked fc_image, whose flash/RAM figures it prints.
cfn_collect_freestanding_libraries(${CMAKE_SOURCE_DIR}/firmware/core core_inputs)
cfn_collect_freestanding_libraries(${CMAKE_SOURCE_DIR}/firmware/node node_inputs)
list(APPEND core_inputs ${node_inputs})
file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/link_check_core_inputs.txt
     CONTENT "$<JOIN:${core_inputs},\n>\n")
add_test(NAME link_check_core
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/link_check.sh ${link_check_tools}
          --image $<TARGET_FILE:fc_image>
          --inputs-file ${CMAKE_CURRENT_BINARY_DIR}/link_check_core_inputs.txt)
set_tests_properties(link_check_core PROPERTIES LABELS "link" TIMEOUT 120)

# link_check_shared: shared/ is freestanding too (protocol codecs, network specs).
cfn_collect_freestanding_libraries(${CMAKE_SOURCE_DIR}/shared shared_inputs)
if(shared_inputs)
  file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/link_check_shared_inputs.txt
       CONTENT "$<JOIN:${shared_inputs},\n>\n")
  add_test(NAME link_check_shared
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/link_check.sh ${link_check_tools}
            --inputs-file ${CMAKE_CURRENT_BINARY_DIR}/link_check_shared_inputs.txt)
  set_tests_properties(link_check_shared PROPERTIES LABELS "link" TIMEOUT 120)
endif()

# link_check_detects_float: the same script on deliberately bad objects must fail, and on a
# clean one pass. The objects are only compiled, never linked into an image.
add_library(link_check_clean STATIC link_check_clean.cpp)
add_library(link_check_bad_float_new STATIC link_check_bad_float_new.cpp)
add_library(link_check_bad_fpu STATIC link_check_bad_fpu.cpp)
target_compile_options(link_check_bad_fpu PRIVATE -mfloat-abi=hard -mfpu=fpv5-d16)
add_test(NAME link_check_detects_float
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/link_check_self_test.sh
          ${CMAKE_CURRENT_SOURCE_DIR}/link_check.sh
          $<TARGET_FILE:link_check_clean> $<TARGET_FILE:link_check_bad_float_new>
          $<TARGET_FILE:link_check_bad_fpu> ${link_check_tools})
set_tests_properties(link_check_detects_float PROPERTIES LABELS "link" TIMEOUT 120)

# link_check_node_stm32h743: the complete node image (core, node, both networks) linked against
# the STM32H743 map (toolchain/stm32h743.ld) must fit its 2 MiB flash and, for .data + .bss, the
# 512 KiB AXI SRAM (the stack has the 128 KiB DTCM; the linker fails on any region overflow).
set(stm32h743_limits --flash-limit 2097152 --ram-limit 524288)
add_test(NAME link_check_node_stm32h743
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/link_check.sh ${link_check_tools}
          --image $<TARGET_FILE:node_image_stm32h743> ${stm32h743_limits})
set_tests_properties(link_check_node_stm32h743 PROPERTIES LABELS "link" TIMEOUT 120)
# ... and the limit check can fail: the same image against a 1 MiB part must be rejected.
add_test(NAME link_check_detects_oversize
  COMMAND bash -c "out=$(bash \"$0\" \"$@\"); rc=$?; echo \"$out\"; [ $rc -eq 1 ] && grep -q 'flash [0-9]* bytes exceeds the limit of 1048576 bytes' <<<\"$out\""
          ${CMAKE_CURRENT_SOURCE_DIR}/link_check.sh ${link_check_tools}
          --image $<TARGET_FILE:node_image_stm32h743> --flash-limit 1048576 --ram-limit 524288)
set_tests_properties(link_check_detects_oversize PROPERTIES LABELS "link" TIMEOUT 120)
