include(GoogleTest)

# One GoogleTest executable per unit of the model, plus end-to-end tests of the command.
function(galvaplan_add_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE galvaplan::model GTest::gtest GTest::gtest_main
                                        galvaplan_warnings)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60)
endfunction()

galvaplan_add_test(cell_parameters_test cell_parameters_test.cpp)
galvaplan_add_test(ludloff_test ludloff_test.cpp)
galvaplan_add_test(dynamics_test dynamics_test.cpp allocation_counter.cpp)
galvaplan_add_test(analysis_test analysis_test.cpp)

galvaplan_add_test(field_schedule_test field_schedule_test.cpp)
galvaplan_add_test(integrators_test integrators_test.cpp allocation_counter.cpp)
galvaplan_add_test(stochastic_test stochastic_test.cpp)
galvaplan_add_test(experiments_test experiments_test.cpp)
galvaplan_add_test(scenario_test scenario_test.cpp)
galvaplan_add_test(verification_test verification_test.cpp)
galvaplan_add_test(chattering_test chattering_test.cpp)
galvaplan_add_test(plant_test plant_test.cpp allocation_counter.cpp)
find_package(Boost 1.71 REQUIRED)  # Boost.Odeint (header-only): the independent reference
target_link_libraries(integrators_test PRIVATE Boost::headers)

galvaplan_add_test(control_test control_test.cpp allocation_counter.cpp)
target_link_libraries(control_test PRIVATE galvaplan::control)
galvaplan_add_test(perfect_knowledge_test perfect_knowledge_test.cpp)
target_link_libraries(perfect_knowledge_test PRIVATE galvaplan::control)

galvaplan_add_test(collocation_test collocation_test.cpp)
target_link_libraries(collocation_test PRIVATE galvaplan::optimal_control)
target_include_directories(collocation_test PRIVATE ${PROJECT_SOURCE_DIR}/optimal_control/src)
target_compile_definitions(collocation_test PRIVATE GALVAPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

galvaplan_add_test(replanning_test replanning_test.cpp)
target_link_libraries(replanning_test PRIVATE galvaplan::optimal_control)
target_compile_definitions(replanning_test PRIVATE GALVAPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

galvaplan_add_test(steered_guess_test steered_guess_test.cpp)
target_link_libraries(steered_guess_test PRIVATE galvaplan::optimal_control)
target_include_directories(steered_guess_test PRIVATE ${PROJECT_SOURCE_DIR}/optimal_control/src)
target_compile_definitions(steered_guess_test PRIVATE GALVAPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

galvaplan_add_test(kkt_ldlt_test kkt_ldlt_test.cpp)
target_link_libraries(kkt_ldlt_test PRIVATE galvaplan::optimal_control)
target_include_directories(kkt_ldlt_test PRIVATE ${PROJECT_SOURCE_DIR}/optimal_control/src)
target_compile_definitions(kkt_ldlt_test PRIVATE GALVAPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

galvaplan_add_test(planner_test planner_test.cpp)
target_link_libraries(planner_test PRIVATE galvaplan::planners)
target_include_directories(planner_test PRIVATE ${PROJECT_SOURCE_DIR}/planners/src)
target_include_directories(planner_test SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
target_link_libraries(planner_test PRIVATE ${OMPL_LIBRARIES})
target_compile_definitions(planner_test PRIVATE GALVAPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

galvaplan_add_test(long_route_test long_route_test.cpp)
target_link_libraries(long_route_test PRIVATE galvaplan::planners)
target_compile_definitions(long_route_test PRIVATE GALVAPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

foreach(cli_suite cli_test cli_scenario_test cli_track_test)
  galvaplan_add_test(${cli_suite} ${cli_suite}.cpp)
  add_dependencies(${cli_suite} galvaplan_cli)
  target_compile_definitions(${cli_suite} PRIVATE
    GALVAPLAN_CLI_PATH="$<TARGET_FILE:galvaplan_cli>"
    GALVAPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
target_link_libraries(cli_track_test PRIVATE nlohmann_json::nlohmann_json)

galvaplan_add_test(tracking_test tracking_test.cpp allocation_counter.cpp)
target_link_libraries(tracking_test PRIVATE galvaplan::control galvaplan::planners)
target_compile_definitions(tracking_test PRIVATE GALVAPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

galvaplan_add_test(lagged_feedback_test lagged_feedback_test.cpp)
target_link_libraries(lagged_feedback_test PRIVATE galvaplan::control galvaplan::planners)
target_compile_definitions(lagged_feedback_test PRIVATE
  GALVAPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

galvaplan_add_test(calibration_test calibration_test.cpp)
target_link_libraries(calibration_test PRIVATE galvaplan::calibration)

# The installed CMake package, used by a separate project (tests/consumer).
add_test(NAME CMakePackage.AConsumerFindsItAndPlans
         COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                 -DWORK_DIR=${PROJECT_BINARY_DIR}/consumer_test
                 -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
set_tests_properties(CMakePackage.AConsumerFindsItAndPlans PROPERTIES TIMEOUT 600)
