# A project that uses an installed galvaplan: find_package, then link galvaplan::planners only.
cmake_minimum_required(VERSION 3.22)
project(galvaplan_consumer LANGUAGES CXX)
find_package(galvaplan 0.1 CONFIG REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE galvaplan::planners)
