# Integration tests: every tests/*_test.cc links the whole library and may use the vdtm binary,
# sample_project and ../shared/datasets. Files named *_slow_test.cc (real COLMAP runs, whole
# captures) are labelled `slow` instead of `integration`: the sanitizer run skips them
# (ctest -LE slow). (One label each: gtest_discover_tests cannot pass a list.)
file(GLOB integration_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cc)
foreach(test_source ${integration_tests})
  get_filename_component(test_name ${test_source} NAME_WE)
  add_executable(${test_name} ${test_source})
  target_link_libraries(${test_name} PRIVATE vdtm_cli GTest::gtest GTest::gtest_main)
  target_compile_definitions(${test_name} PRIVATE
    VDTM_SOURCE_DIR="${CMAKE_SOURCE_DIR}" VDTM_BINARY_DIR="${CMAKE_BINARY_DIR}"
    VDTM_EXE="$<TARGET_FILE:vdtm>")
  add_dependencies(${test_name} vdtm)
  set(labels integration)
  if(test_name MATCHES "_slow_test$")
    set(labels slow)
  endif()
  # The commands the tests run cache prepared sources in the build folder, not the user's cache.
  gtest_discover_tests(${test_name} WORKING_DIRECTORY ${CMAKE_BINARY_DIR}
                       DISCOVERY_TIMEOUT 60 PROPERTIES LABELS ${labels}
                       ENVIRONMENT "VDTM_CACHE_DIR=${CMAKE_BINARY_DIR}/test_source_cache")
endforeach()
