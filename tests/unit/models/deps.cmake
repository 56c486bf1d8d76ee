# unit_models runs a loopback OpenAI-compatible server with cpp-httplib.
# Debian's libcpp-httplib-dev is a compiled library (not header-only): link
# -lcpp-httplib and use its pkg-config flags so the class layouts match.
find_package(PkgConfig REQUIRED)
pkg_check_modules(VIRESKILL_CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
target_link_libraries(unit_models PRIVATE PkgConfig::VIRESKILL_CPP_HTTPLIB nlohmann_json::nlohmann_json)
