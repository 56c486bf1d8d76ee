// The Catch2 main, alone in its file so it compiles once, at -O0.
#define CATCH_CONFIG_MAIN
#include <catch2/catch.hpp>
