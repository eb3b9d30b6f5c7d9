add_library(galvaplan_model
  src/adaptive_integrator.cpp
  src/analysis.cpp
  src/cell_parameters.cpp
  src/dynamics.cpp
  src/experiments.cpp
  src/exponential_integrator.cpp
  src/field_schedule.cpp
  src/ludloff_forces.cpp
  src/ludloff_geometry.cpp
  src/monte_carlo.cpp
  src/obstacle_index.cpp
  src/plant.cpp
  src/random_route.cpp
  src/route_judge.cpp
  src/scenario.cpp
  src/scenario_reader.cpp
  src/simulation.cpp
  src/sway.cpp
  src/verification.cpp
)
add_library(galvaplan::model ALIAS galvaplan_model)
target_include_directories(galvaplan_model PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
find_package(Threads REQUIRED)
find_package(Boost 1.71 REQUIRED)  # Boost.Geometry's rtree (header-only): obstacle_index.cpp
find_package(yaml-cpp REQUIRED)
target_link_libraries(galvaplan_model PUBLIC Eigen3::Eigen PRIVATE Threads::Threads Boost::headers yaml-cpp $<BUILD_INTERFACE:galvaplan_warnings>)
target_compile_features(galvaplan_model PUBLIC cxx_std_20)
set_target_properties(galvaplan_model PROPERTIES OUTPUT_NAME galvaplan_model)
set_target_properties(galvaplan_model PROPERTIES EXPORT_NAME model)
install(TARGETS galvaplan_model EXPORT galvaplanTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
