# Cyphal/CAN framing, reassembler, codecs and bus load: host and Cortex-M7 (QEMU).
cfn_unit_test(cfn_protocol_test
  SOURCES cyphal_can_test.cpp reassembler_test.cpp messages_test.cpp
  LIBS cfn_protocol)

# libFuzzer target for the frame decoder and reassembler. The project compiler is g++, so the
# target is built by calling clang++ directly on the freestanding sources, with ASan + UBSan.
if(NOT CFN_TARGET STREQUAL "cortex-m7")
  find_program(CFN_CLANGXX NAMES clang++ clang++-14)
  if(CFN_CLANGXX)
    set(_root ${CMAKE_CURRENT_SOURCE_DIR}/../../..)
    set(_protocol_sources ${_root}/shared/protocol/cyphal_can.cpp ${_root}/shared/protocol/messages.cpp)
    set(_fuzzer ${CMAKE_CURRENT_BINARY_DIR}/cfn_protocol_fuzz)
    add_custom_command(OUTPUT ${_fuzzer}
      COMMAND ${CFN_CLANGXX} -std=c++17 -O1 -g -fsanitize=fuzzer,address,undefined
              -fno-sanitize-recover=undefined -I${_root}
              ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_reassembler.cpp ${_protocol_sources} -o ${_fuzzer}
      DEPENDS fuzz_reassembler.cpp fuzz_format.hpp ${_protocol_sources}
              ${_root}/shared/protocol/cyphal_can.hpp ${_root}/shared/protocol/messages.hpp
      COMMENT "clang++ libFuzzer target cfn_protocol_fuzz" VERBATIM)
    add_executable(cfn_protocol_fuzz_seeds fuzz_seed_corpus.cpp)
    target_link_libraries(cfn_protocol_fuzz_seeds PRIVATE cfn_protocol)
    target_include_directories(cfn_protocol_fuzz_seeds PRIVATE ${_root})
    set(_seeds ${CMAKE_CURRENT_BINARY_DIR}/fuzz_seeds)
    add_custom_command(OUTPUT ${_seeds}/camera
      COMMAND ${CMAKE_COMMAND} -E make_directory ${_seeds}
      COMMAND cfn_protocol_fuzz_seeds ${_seeds}
      DEPENDS cfn_protocol_fuzz_seeds COMMENT "seed corpus for cfn_protocol_fuzz" VERBATIM)
    add_custom_target(cfn_protocol_fuzz_target ALL DEPENDS ${_fuzzer} ${_seeds}/camera)
    # New inputs go to a scratch corpus; the seeds stay as generated. Seeded, and bounded by
    # 200000 inputs or 30 s, whichever comes first (about 1300 inputs/s on a loaded 2-core box).
    add_test(NAME protocol_fuzz_reassembler
      COMMAND ${CMAKE_COMMAND} -E env ASAN_OPTIONS=detect_leaks=1 UBSAN_OPTIONS=halt_on_error=1
              sh -c "rm -rf fuzz_work && mkdir fuzz_work && exec \"$0\" -runs=200000 -max_total_time=30 -seed=1 -max_len=4096 fuzz_work \"$1\""
              ${_fuzzer} ${_seeds}
      WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
    set_tests_properties(protocol_fuzz_reassembler PROPERTIES LABELS "host;fuzz" TIMEOUT 300 COST 31)  # its seconds: started early
  endif()
endif()
