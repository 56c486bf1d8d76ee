# unit_planning runs the real OpenAiClient against the loopback server of
# tests/unit/models (cpp-httplib; see tests/unit/models/deps.cmake).
find_package(PkgConfig REQUIRED)
pkg_check_modules(VIRESKILL_CPP_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
target_link_libraries(unit_planning PRIVATE PkgConfig::VIRESKILL_CPP_HTTPLIB nlohmann_json::nlohmann_json)
