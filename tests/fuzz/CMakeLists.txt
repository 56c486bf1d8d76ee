# Fuzz targets. With clang: libFuzzer binaries (-fsanitize=fuzzer); configure
# with the `fuzz` preset so the library is instrumented too. With other
# compilers: the same entry points driven by a replay main over the seed
# corpus, registered as ctest cases so CI exercises them.
set(_fuzz_corpus ${CMAKE_CURRENT_SOURCE_DIR}/corpus)

add_executable(fuzz_lmp fuzz_lmp.cpp)
target_link_libraries(fuzz_lmp PRIVATE vireskill::vireskill vireskill_warnings)
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  target_compile_definitions(fuzz_lmp PRIVATE VIRESKILL_LIBFUZZER)
  target_compile_options(fuzz_lmp PRIVATE -fsanitize=fuzzer)
  target_link_options(fuzz_lmp PRIVATE -fsanitize=fuzzer)
  # A short bounded run over the seeds (no mutation) keeps ctest fast.
  add_test(NAME fuzz_lmp_seeds COMMAND fuzz_lmp -runs=0 ${_fuzz_corpus}/lmp)
else()
  add_test(NAME fuzz_lmp_seeds COMMAND fuzz_lmp ${_fuzz_corpus}/lmp)
endif()
set_tests_properties(fuzz_lmp_seeds PROPERTIES TIMEOUT 120)
