# The libFuzzer targets, a project of their own: built with clang (libFuzzer, ASan, UBSan; the
# main build uses GCC) from the sources of the tree they exercise. tests/CMakeLists.txt builds
# it into build/fuzz when clang++-14 is installed and runs each target briefly as the CTest test
# fuzz.<target> (tests/fuzz/run_fuzzer.sh); corpus/<target>/ holds its checked-in seeds.
cmake_minimum_required(VERSION 3.25)
project(nonholo_fuzz LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
get_filename_component(NONHOLO_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../.. ABSOLUTE)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(SQLite3 REQUIRED)

# Every object is instrumented for coverage and sanitized; undefined behaviour stops the run
# like a crash. Only the targets link libFuzzer's main().
set(SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=all)
add_compile_options(-g -O1 -fno-omit-frame-pointer -fsanitize=fuzzer-no-link ${SANITIZERS}
                    -Wall -Wextra -Wpedantic -Wshadow)
add_link_options(${SANITIZERS})
include_directories(${NONHOLO_SOURCE_DIR})

file(GLOB_RECURSE ENGINE_SOURCES CONFIGURE_DEPENDS ${NONHOLO_SOURCE_DIR}/engine/*.cc)
add_library(fuzz_engine STATIC ${ENGINE_SOURCES})
target_link_libraries(fuzz_engine PUBLIC Eigen3::Eigen Boost::headers)

# nonholo_fuzz(NAME SOURCE... [LIBS LIB...]): the executable NAME_fuzz from NAME_fuzz.cc and
# the given sources (paths from the top of the tree), linked with LIBS.
function(nonholo_fuzz name)
  cmake_parse_arguments(PARSE_ARGV 1 ARG "" "" "LIBS")
  list(TRANSFORM ARG_UNPARSED_ARGUMENTS PREPEND ${NONHOLO_SOURCE_DIR}/)
  add_executable(${name}_fuzz ${name}_fuzz.cc ${ARG_UNPARSED_ARGUMENTS})
  target_link_options(${name}_fuzz PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name}_fuzz PRIVATE ${ARG_LIBS} nlohmann_json::nlohmann_json)
endfunction()

# One line per target (tests/CMakeLists.txt registers a test for every *_fuzz.cc).
nonholo_fuzz(scenario server/json/scenario_json.cc server/json/json_reader.cc LIBS fuzz_engine)
# The study bodies of study_json.cc name run and study states as the store does: it links store/
# (and the shard states of jobs/cluster_scripts.cc).
file(GLOB STORE_SOURCES RELATIVE ${NONHOLO_SOURCE_DIR} ${NONHOLO_SOURCE_DIR}/server/store/*.cc)
nonholo_fuzz(study server/json/study_json.cc server/json/scenario_json.cc server/json/json_reader.cc
             server/json/run_json.cc server/jobs/cluster_scripts.cc ${STORE_SOURCES}
             LIBS fuzz_engine SQLite::SQLite3)
# run_json.cc (the study bodies share its number writers) names the version in the health body.
target_compile_definitions(study_fuzz PRIVATE NONHOLO_SOURCE_DIR="${NONHOLO_SOURCE_DIR}"
                                             NONHOLO_VERSION="fuzz")
nonholo_fuzz(series_chunk server/store/series_codec.cc)
nonholo_fuzz(cursor server/http/cursor.cc server/http/query.cc server/http/problem.cc)
nonholo_fuzz(query server/http/query.cc server/http/text.cc server/http/problem.cc)
nonholo_fuzz(expression LIBS fuzz_engine)
