# The blob parser (and the evaluator behind it) under libFuzzer with AddressSanitizer
# and UndefinedBehaviorSanitizer, run for a bounded time as a ctest test (label `fuzz`)
# so that every CI run fuzzes. libFuzzer comes with clang, not gcc: the fuzzer is built
# with clang++ explicitly, whatever the project's compiler (scripts/setup.sh installs
# clang and libclang-rt-14-dev).
set(MQRBF_FUZZ_SECONDS 25 CACHE STRING "How long ctest runs the blob fuzzer")
find_program(MQRBF_CLANGXX NAMES clang++-14 clang++)

if(NOT MQRBF_CLANGXX)
  # Never skipped silently: the test is there, and fails saying why.
  add_test(NAME fuzz_blob_parser
    COMMAND sh -c "echo 'clang++ not found: run scripts/setup.sh (clang, libclang-rt-14-dev)'; exit 1")
  return()
endif()

# Beside the other programs, not at the custom target's own path (Ninja refuses both).
set(fuzzer ${CMAKE_BINARY_DIR}/bin/mqrbf_blob_fuzzer)
file(GLOB firmware_headers CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/firmware/include/mqrbf/*.hpp)
add_custom_command(OUTPUT ${fuzzer}
  COMMAND ${MQRBF_CLANGXX} -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
          -Wall -Wextra -Werror -I${PROJECT_SOURCE_DIR}/firmware/include
          ${CMAKE_CURRENT_SOURCE_DIR}/blob_fuzz.cpp ${PROJECT_SOURCE_DIR}/firmware/src/blob.cpp -o ${fuzzer}
  DEPENDS blob_fuzz.cpp ${PROJECT_SOURCE_DIR}/firmware/src/blob.cpp ${firmware_headers}
  COMMENT "Building the blob fuzzer with ${MQRBF_CLANGXX} (libFuzzer)"
  VERBATIM)
add_custom_target(mqrbf_blob_fuzzer ALL DEPENDS ${fuzzer})

# Seeds: the examples exported by the tool; then a bounded run from them.
set(corpus ${CMAKE_CURRENT_BINARY_DIR}/corpus)
add_test(NAME fuzz_blob_seeds
  COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/make_seeds.sh $<TARGET_FILE:mqrbf> ${PROJECT_SOURCE_DIR}/examples ${corpus})
set_tests_properties(fuzz_blob_seeds PROPERTIES FIXTURES_SETUP blob_fuzz_corpus LABELS fuzz)
add_test(NAME fuzz_blob_parser
  COMMAND ${fuzzer} -max_total_time=${MQRBF_FUZZ_SECONDS} -timeout=10 -rss_limit_mb=2048 -print_final_stats=1
          ${corpus}/work ${corpus}/seeds)
set_tests_properties(fuzz_blob_parser PROPERTIES
  FIXTURES_REQUIRED blob_fuzz_corpus
  LABELS fuzz
  TIMEOUT 300)
