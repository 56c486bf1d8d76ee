# Fuzz targets, one per untrusted-text parser. With clang: libFuzzer binaries
# (-fsanitize=fuzzer); configure with the `fuzz` preset so the library is
# instrumented too. With other compilers: the same entry points driven by
# replay_main.cpp (every seed, then seeded mutations of it). Either way a
# short bounded run over the seed corpus is a ctest case, so CI exercises
# every target; docs/testing.md gives the longer libFuzzer runs.
set(_fuzz_corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  add_library(vireskill_fuzz_replay OBJECT replay_main.cpp)
  target_link_libraries(vireskill_fuzz_replay PRIVATE vireskill_warnings)
endif()

# vireskill_add_fuzz(<name> <corpus subfolder> <mutations per seed> <libraries>...)
function(vireskill_add_fuzz name corpus mutations)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN} vireskill_warnings)
  if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    target_compile_definitions(${name} PRIVATE VIRESKILL_LIBFUZZER)
    target_compile_options(${name} PRIVATE -fsanitize=fuzzer)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    # A short bounded run: the seeds, then a few thousand mutations.
    add_test(NAME ${name}_seeds COMMAND ${name} -runs=2000 -seed=1 ${_fuzz_corpus}/${corpus})
  else()
    target_sources(${name} PRIVATE $<TARGET_OBJECTS:vireskill_fuzz_replay>)
    add_test(NAME ${name}_seeds COMMAND ${name} --mutations ${mutations} ${_fuzz_corpus}/${corpus})
  endif()
  set_tests_properties(${name}_seeds PROPERTIES TIMEOUT 120 LABELS fuzz)
endfunction()

vireskill_add_fuzz(fuzz_lmp lmp 1000 vireskill::vireskill)
vireskill_add_fuzz(fuzz_wire wire 20000 vireskill::vireskill)
vireskill_add_fuzz(fuzz_model_config model_config 20000 vireskill::vireskill)
vireskill_add_fuzz(fuzz_journal journal 20000 vireskill::vireskill)
vireskill_add_fuzz(fuzz_urdf urdf 2000 vireskill::vireskill)
vireskill_add_fuzz(fuzz_png png 5000 vireskill::vireskill)
if(TARGET vireskill_c)
  vireskill_add_fuzz(fuzz_capi capi 5000 vireskill::c)
endif()
if(TARGET vireskill_mujoco)
  vireskill_add_fuzz(fuzz_task task 10000 vireskill::vireskill vireskill::mujoco)
  vireskill_add_fuzz(fuzz_bddl bddl 3000 vireskill::vireskill vireskill::mujoco)
endif()
