# Warnings for our own targets only (never for third-party headers).
add_library(vireskill_warnings INTERFACE)
target_compile_options(vireskill_warnings INTERFACE
  $<$<COMPILE_LANG_AND_ID:CXX,GNU>:-Wshadow=local>
  $<$<COMPILE_LANG_AND_ID:CXX,GNU,Clang>:-Wall -Wextra -Wpedantic -Wnon-virtual-dtor
    # Aggregates with default member initialisers + designated initialisers are
    # the API style (docs/architecture.md, "Build and packaging"); GCC would warn
    # on every omitted member.
    -Wno-missing-field-initializers>
  $<$<COMPILE_LANG_AND_ID:C,GNU,Clang>:-Wall -Wextra -Wpedantic>)
