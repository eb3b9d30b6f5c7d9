# Small programs using the library API the way a user's code would.
add_executable(weave_speed weave_speed.cpp)
target_link_libraries(weave_speed PRIVATE galvaplan::galvaplan galvaplan_warnings)

add_executable(plan_route plan_route.cpp)
target_link_libraries(plan_route PRIVATE galvaplan::galvaplan galvaplan_warnings)
target_compile_definitions(plan_route PRIVATE GALVAPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(plan_then_simulate_noisy plan_then_simulate_noisy.cpp)
target_link_libraries(plan_then_simulate_noisy PRIVATE galvaplan::galvaplan galvaplan_warnings)
target_compile_definitions(plan_then_simulate_noisy PRIVATE GALVAPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(replan replan.cpp)
target_link_libraries(replan PRIVATE galvaplan::galvaplan galvaplan_warnings)
target_compile_definitions(replan PRIVATE GALVAPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_executable(closed_loop closed_loop.cpp)
target_link_libraries(closed_loop PRIVATE galvaplan::galvaplan galvaplan_warnings)
target_compile_definitions(closed_loop PRIVATE GALVAPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
