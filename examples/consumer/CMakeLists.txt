# A separate project that uses an installed vireskill through find_package only.
cmake_minimum_required(VERSION 3.21)
project(vireskill_consumer LANGUAGES CXX)
find_package(vireskill 0.1 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE vireskill::vireskill)
