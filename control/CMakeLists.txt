add_library(galvaplan_control
  src/baselines.cpp
  src/closed_loop.cpp
  src/controller_tally.cpp
  src/controllers.cpp
  src/perfect_knowledge.cpp
  src/receding_horizon.cpp
  src/state_estimator.cpp
  src/tracking.cpp
)
add_library(galvaplan::control ALIAS galvaplan_control)
target_include_directories(galvaplan_control PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
find_package(Threads REQUIRED)
target_link_libraries(galvaplan_control PUBLIC galvaplan::model galvaplan::optimal_control PRIVATE Threads::Threads $<BUILD_INTERFACE:galvaplan_warnings>)
target_compile_features(galvaplan_control PUBLIC cxx_std_20)
set_target_properties(galvaplan_control PROPERTIES OUTPUT_NAME galvaplan_control)
set_target_properties(galvaplan_control PROPERTIES EXPORT_NAME control)
install(TARGETS galvaplan_control EXPORT galvaplanTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
