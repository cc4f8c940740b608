cmake_minimum_required(VERSION 3.25)
project(nonholo VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# A compiler cache speeds up rebuilds where one is installed; the build does not need it.
find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()
add_compile_options(-Wall -Wextra -Wpedantic -Wshadow)

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(Boost 1.74 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)
find_package(SQLite3 REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)

# engine/: plants, references, controllers, closed loop, integrators, metrics. Eigen and Boost only.
file(GLOB ENGINE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/engine/*.cc)
add_library(engine STATIC ${ENGINE_SOURCES})
target_include_directories(engine PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(engine PUBLIC Eigen3::Eigen Boost::headers)

# server/: by concern, each folder one home: json/ (the codec: the only code that knows field
# names), store/ (the only code that speaks SQL), jobs/ (the run service: no HTTP), http/ (the
# only code that knows HTTP), cli/ (the subcommands; cli/main.cc is the executable's).
file(GLOB_RECURSE SERVER_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/server/*.cc)
list(REMOVE_ITEM SERVER_SOURCES ${PROJECT_SOURCE_DIR}/server/cli/main.cc)
add_library(nonholo_server STATIC ${SERVER_SOURCES})
target_compile_definitions(nonholo_server PUBLIC NONHOLO_VERSION="${PROJECT_VERSION}")
target_link_libraries(nonholo_server PUBLIC engine nlohmann_json::nlohmann_json SQLite::SQLite3
                                            PkgConfig::HTTPLIB Threads::Threads)

add_executable(nonholo server/cli/main.cc)
target_link_libraries(nonholo PRIVATE nonholo_server)

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
