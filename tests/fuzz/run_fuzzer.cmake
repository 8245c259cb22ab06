# Runs one libFuzzer target for SECONDS on a working copy of its seed corpus; fails on any crash,
# leak, sanitizer report or timeout of a single input.
file(REMOVE_RECURSE ${CORPUS_DIR})
file(MAKE_DIRECTORY ${CORPUS_DIR})
if(EXISTS ${SEED_DIR})
  file(GLOB seeds ${SEED_DIR}/*)
  file(COPY ${seeds} DESTINATION ${CORPUS_DIR})
endif()
execute_process(
  COMMAND ${FUZZER} -max_total_time=${SECONDS} -max_len=65536 -timeout=10 -rss_limit_mb=2048
          -print_final_stats=1 ${CORPUS_DIR}
  RESULT_VARIABLE result)
if(NOT result EQUAL 0)
  message(FATAL_ERROR "fuzzer ${FUZZER} failed (exit ${result}); the crashing input is in the working directory")
endif()
