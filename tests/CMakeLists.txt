find_package(GTest REQUIRED)
include(GoogleTest)

# One GoogleTest binary per module: tests/engine/<module>_test.cc (linking only the engine) and
# tests/server/<module>_test.cc (linking the server library, HTTP included).
function(nonholo_gtest src library)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE ${library} GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE NONHOLO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()
file(GLOB ENGINE_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/engine/*_test.cc)
file(GLOB SERVER_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/server/*_test.cc)
foreach(src IN LISTS ENGINE_TESTS)
  nonholo_gtest(${src} engine)
endforeach()
foreach(src IN LISTS SERVER_TESTS)
  nonholo_gtest(${src} nonholo_http)
endforeach()

# API tests: curl against a real `nonholo serve` process.
file(GLOB API_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/api/*_test.sh)
foreach(script IN LISTS API_TESTS)
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME api.${name} COMMAND bash ${script} $<TARGET_FILE:nonholo>)
  set_tests_properties(api.${name} PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE)
endforeach()

# Slurm tests: a real single-node Slurm cluster brought up under a temporary directory
# (tests/slurm/cluster.sh); skipped (exit 77) where Slurm is not installed.
file(GLOB SLURM_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/slurm/*_test.sh)
foreach(script IN LISTS SLURM_TESTS)
  get_filename_component(name ${script} NAME_WE)
  string(REGEX REPLACE "_test$" "" name ${name})
  add_test(NAME slurm.${name} COMMAND bash ${script} $<TARGET_FILE:nonholo>)
  set_tests_properties(slurm.${name} PROPERTIES TIMEOUT 300 RUN_SERIAL TRUE SKIP_RETURN_CODE 77)
endforeach()

# Browser tests: Debian's Chromium driven by playwright-core under node's test runner.
file(GLOB WEB_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/web/*.test.mjs)
foreach(script IN LISTS WEB_TESTS)
  get_filename_component(name ${script} NAME_WE)
  add_test(NAME web.${name} COMMAND node --test ${script})
  set_tests_properties(web.${name} PROPERTIES TIMEOUT 900 RUN_SERIAL TRUE
                       ENVIRONMENT "NONHOLO_BIN=$<TARGET_FILE:nonholo>")
endforeach()

# Fuzzing: tests/fuzz is a project of its own, built with clang++-14 (libFuzzer, ASan, UBSan)
# into build/fuzz as part of this build. fuzz.<target> replays the target's checked-in corpus
# and fuzzes it for a few seconds; without clang++-14 (or with NONHOLO_FUZZ=OFF) the tests are
# reported as skipped.
option(NONHOLO_FUZZ "Build the fuzz targets (clang++-14) and run each briefly as a test" ON)
find_program(NONHOLO_FUZZ_CXX clang++-14)
if(NONHOLO_FUZZ AND NONHOLO_FUZZ_CXX)
  # The sanitizers' and libFuzzer's runtime come in another package than the compiler.
  set(probe ${CMAKE_CURRENT_BINARY_DIR}/fuzz_probe.cc)
  file(WRITE ${probe} "extern \"C\" int LLVMFuzzerTestOneInput(const char*, unsigned long) { return 0; }\n")
  execute_process(COMMAND ${NONHOLO_FUZZ_CXX} -fsanitize=fuzzer,address,undefined ${probe}
                          -o ${CMAKE_CURRENT_BINARY_DIR}/fuzz_probe
                  RESULT_VARIABLE probe_failed OUTPUT_QUIET ERROR_QUIET)
endif()
if(NOT NONHOLO_FUZZ)
  set(fuzz_skipped "NONHOLO_FUZZ is OFF")
elseif(NOT NONHOLO_FUZZ_CXX)
  set(fuzz_skipped "clang++-14 is not installed (server/install_deps.sh installs it)")
elseif(probe_failed)
  set(fuzz_skipped "clang++-14 cannot link a libFuzzer target (libclang-rt-14-dev missing?)")
else()
  include(ExternalProject)
  ExternalProject_Add(fuzzers
    SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/fuzz
    BINARY_DIR ${PROJECT_BINARY_DIR}/fuzz
    CMAKE_ARGS -DCMAKE_CXX_COMPILER=${NONHOLO_FUZZ_CXX}
               -DCMAKE_CXX_COMPILER_LAUNCHER=${CMAKE_CXX_COMPILER_LAUNCHER}
    INSTALL_COMMAND ""
    BUILD_ALWAYS ON)
endif()
file(GLOB FUZZ_TARGETS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/*_fuzz.cc)
foreach(src IN LISTS FUZZ_TARGETS)
  get_filename_component(binary ${src} NAME_WE)
  string(REGEX REPLACE "_fuzz$" "" name ${binary})
  if(fuzz_skipped)
    add_test(NAME fuzz.${name} COMMAND bash -c "echo '${fuzz_skipped}: ${name} not fuzzed'; exit 77")
  else()
    add_test(NAME fuzz.${name} COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/run_fuzzer.sh
                                       ${PROJECT_BINARY_DIR}/fuzz/${binary} 15)
  endif()
  set_tests_properties(fuzz.${name} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300)
endforeach()

find_package(benchmark QUIET)
if(benchmark_FOUND)
  add_subdirectory(bench)
endif()
