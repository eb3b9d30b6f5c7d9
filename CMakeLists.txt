cmake_minimum_required(VERSION 3.22)
project(galvaplan VERSION 0.1.0 LANGUAGES CXX)

# galvaplan: electric-field schedules steering a Paramecium cell (Ogawa et al. 2006).
# Layout and conventions: see docs/ and the README.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
# The static libraries also go into the Python module (a shared object).
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
include(GNUInstallDirs)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GALVAPLAN_WERROR "Treat compiler warnings as errors (on in CI)" OFF)
option(GALVAPLAN_BUILD_TESTS "Build the GoogleTest suites" ON)
option(GALVAPLAN_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(GALVAPLAN_FUZZ "Build the libFuzzer targets (clang; make fuzz)" OFF)
set(GALVAPLAN_SANITIZE "" CACHE STRING "Sanitizers for every target, e.g. address,undefined (make sanitize)")

if(GALVAPLAN_SANITIZE)
  add_compile_options(-fsanitize=${GALVAPLAN_SANITIZE} -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=${GALVAPLAN_SANITIZE})
endif()
if(GALVAPLAN_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

# Warnings for galvaplan's own targets only (third-party headers are included as SYSTEM).
add_library(galvaplan_warnings INTERFACE)
target_compile_options(galvaplan_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow)
# GCC 12 reports false -Wrestrict positives inside std::string's operator+ at -O2 (GCC bug
# 105329); they are not about our code.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  target_compile_options(galvaplan_warnings INTERFACE -Wno-restrict)
endif()
if(GALVAPLAN_WERROR)
  target_compile_options(galvaplan_warnings INTERFACE -Werror)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.2 REQUIRED)

add_subdirectory(model)
add_subdirectory(optimal_control)
add_subdirectory(planners)
add_subdirectory(control)
add_subdirectory(calibration)
add_subdirectory(cli)
add_subdirectory(examples)

# Umbrella target: everything a user's program links against.
add_library(galvaplan INTERFACE)
add_library(galvaplan::galvaplan ALIAS galvaplan)
target_link_libraries(galvaplan INTERFACE galvaplan::model galvaplan::optimal_control
                      galvaplan::planners galvaplan::control galvaplan::calibration)
set_target_properties(galvaplan PROPERTIES EXPORT_NAME galvaplan)
install(TARGETS galvaplan EXPORT galvaplanTargets)

# The CMake package (docs/usage.md): cmake --install build --prefix P, then in a consumer
# find_package(galvaplan CONFIG REQUIRED) with CMAKE_PREFIX_PATH=P.
include(CMakePackageConfigHelpers)
set(GALVAPLAN_CMAKE_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/galvaplan)
install(EXPORT galvaplanTargets NAMESPACE galvaplan:: DESTINATION ${GALVAPLAN_CMAKE_DIR})
configure_package_config_file(cmake/galvaplanConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/galvaplanConfig.cmake INSTALL_DESTINATION ${GALVAPLAN_CMAKE_DIR})
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/galvaplanConfigVersion.cmake
  VERSION ${PROJECT_VERSION} COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/galvaplanConfig.cmake
              ${CMAKE_CURRENT_BINARY_DIR}/galvaplanConfigVersion.cmake
              cmake/galvaplanKktLibraries.cmake
        DESTINATION ${GALVAPLAN_CMAKE_DIR})

if(GALVAPLAN_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()

# After enable_testing(): it registers the pytest suite.
add_subdirectory(python)

if(GALVAPLAN_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

if(GALVAPLAN_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
