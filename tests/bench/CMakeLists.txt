# Google Benchmark binaries; built with the project, never part of the test run.
# engine_*_bench.cc link only the engine; the others link the server library.
file(GLOB BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
foreach(src IN LISTS BENCH_SOURCES)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  if(name MATCHES "^engine_")
    target_link_libraries(${name} PRIVATE engine benchmark::benchmark)
  else()
    target_link_libraries(${name} PRIVATE nonholo_server benchmark::benchmark)
  endif()
  target_compile_definitions(${name} PRIVATE NONHOLO_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()

# The hand-fused RK4 yardstick as its own small process (paper_kernel.h; no engine, no library).
add_executable(paper_kernel paper_kernel.cc)
target_include_directories(paper_kernel PRIVATE ${PROJECT_SOURCE_DIR})
