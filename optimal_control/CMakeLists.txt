find_package(PkgConfig REQUIRED)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
include(${PROJECT_SOURCE_DIR}/cmake/galvaplanKktLibraries.cmake)

add_library(galvaplan_optimal_control
  src/collocation.cpp
  src/initial_guess.cpp
  src/guess_path.cpp
  src/mesh_refinement.cpp
  src/replanning.cpp
  src/steered_guess.cpp
  src/ipopt_options.cpp
  src/ipopt_problem.cpp
  src/kkt_ldlt.cpp
  src/kkt_mumps.cpp
  src/transcription.cpp
)
add_library(galvaplan::optimal_control ALIAS galvaplan_optimal_control)
target_include_directories(galvaplan_optimal_control PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
# Ipopt, SuiteSparse and MUMPS stay private: none of their types appears in a public header.
target_link_libraries(galvaplan_optimal_control PUBLIC galvaplan::model
                      PRIVATE PkgConfig::IPOPT galvaplan::kkt_libraries
                              $<BUILD_INTERFACE:galvaplan_warnings>)
set_target_properties(galvaplan_optimal_control PROPERTIES EXPORT_NAME optimal_control)
install(TARGETS galvaplan_optimal_control EXPORT galvaplanTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
