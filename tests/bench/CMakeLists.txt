# Google Benchmark suites: one executable per bench_*.cpp file (bench_voxel.cpp -> bench_voxel).
# Benchmarks are not tests: they are run by scripts/bench, never by ctest.
find_package(benchmark REQUIRED)
file(GLOB _benches CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src IN LISTS _benches)
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE vireskill::vireskill benchmark::benchmark vireskill_warnings)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src)
endforeach()
