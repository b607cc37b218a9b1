# The quantizer, the exporter, the integer reference, and the firmware kernels against it.
if(TARGET cfn_export AND TARGET cfn_weights)
  cfn_host_test(export_quantizer_test SOURCES test_quantizer.cpp LIBS cfn_export)
  cfn_host_test(export_reference_test SOURCES test_reference.cpp LIBS cfn_export cfn_nn)
  cfn_host_test(export_bit_exact_test SOURCES test_bit_exact.cpp LIBS cfn_export cfn_nn cfn_weights)
  cfn_host_test(export_accuracy_test SOURCES test_accuracy.cpp LIBS cfn_export cfn_nn cfn_weights)
  cfn_host_test(export_files_test SOURCES test_exporter.cpp LIBS cfn_export cfn_nn cfn_weights)
endif()
if(TARGET export_files_test)
  target_compile_definitions(export_files_test PRIVATE CFN_CXX_COMPILER="${CMAKE_CXX_COMPILER}")
  # GCC 12 warns -Wmaybe-uninitialized inside libstdc++'s <regex> (std::function moved in the
  # NFA's states) when this test's one std::regex is compiled with ASan: a false positive
  # inside the library, not in our code (14 warnings in the ASan build before this). Silenced
  # for this test file only, with GCC only.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_compile_options(export_files_test PRIVATE -Wno-maybe-uninitialized)
  endif()
endif()
if(TARGET cfn_export AND TARGET cfn_weights AND TARGET cfn_learn)
  cfn_host_test(export_model_file_test SOURCES test_model_file.cpp LIBS cfn_export cfn_learn cfn_weights)
endif()
