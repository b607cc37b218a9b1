# Runs a target test image that must fail, and checks that it failed the right way.
# -DQEMU_COMMAND=<command, "@@" between arguments> -DIMAGE=<elf> -DEXPECT_STATUS=<n>
# -DEXPECT_LINES=<regexes, "@@" between them>
string(REPLACE "@@" ";" QEMU_COMMAND "${QEMU_COMMAND}")
string(REPLACE "@@" ";" EXPECT_LINES "${EXPECT_LINES}")
execute_process(COMMAND ${QEMU_COMMAND} ${IMAGE}
                OUTPUT_VARIABLE output ERROR_VARIABLE output RESULT_VARIABLE status
                TIMEOUT 120)
message("${output}")
set(problems "")
if(NOT status STREQUAL "${EXPECT_STATUS}")
  string(APPEND problems "exit status '${status}', expected ${EXPECT_STATUS}\n")
endif()
foreach(pattern IN LISTS EXPECT_LINES)
  if(NOT output MATCHES "${pattern}")
    string(APPEND problems "output lacks /${pattern}/\n")
  endif()
endforeach()
if(problems)
  message(FATAL_ERROR "${IMAGE} did not fail as expected:\n${problems}")
endif()
