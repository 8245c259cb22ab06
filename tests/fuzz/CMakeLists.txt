# libFuzzer targets for the file readers (clang only: configure with -DVDTM_FUZZ=ON).
# Each tests/fuzz/<name>_fuzz.cc becomes an executable and a ctest `fuzz.<name>` that runs it for
# VDTM_FUZZ_SECONDS on a corpus seeded from tests/fuzz/corpus/<name>/ (copied, never modified).
set(VDTM_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz target runs in the test suite")
file(GLOB fuzzers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_fuzz.cc)
add_custom_target(fuzzers)
foreach(fuzz_source ${fuzzers})
  get_filename_component(fuzz_name ${fuzz_source} NAME_WE)
  string(REGEX REPLACE "_fuzz$" "" short_name ${fuzz_name})
  add_executable(${fuzz_name} ${fuzz_source})
  if(short_name MATCHES "^(ply|obj)")
    target_link_libraries(${fuzz_name} PRIVATE vdtm_meshio)
  else()
    target_link_libraries(${fuzz_name} PRIVATE vdtm_colmap)
  endif()
  target_link_options(${fuzz_name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzzers ${fuzz_name})
  set(corpus_dir ${CMAKE_CURRENT_BINARY_DIR}/corpus/${short_name})
  add_test(NAME fuzz.${short_name}
           COMMAND ${CMAKE_COMMAND}
             -DFUZZER=$<TARGET_FILE:${fuzz_name}>
             -DSEED_DIR=${CMAKE_CURRENT_SOURCE_DIR}/corpus/${short_name}
             -DCORPUS_DIR=${corpus_dir}
             -DSECONDS=${VDTM_FUZZ_SECONDS}
             -P ${CMAKE_CURRENT_SOURCE_DIR}/run_fuzzer.cmake)
  set_tests_properties(fuzz.${short_name} PROPERTIES LABELS fuzz TIMEOUT 600)
endforeach()
