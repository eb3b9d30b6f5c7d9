# Google Benchmark programs. Report ratios against a baseline measured in the same run.
function(galvaplan_add_benchmark name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE galvaplan::model benchmark::benchmark galvaplan_warnings)
endfunction()

galvaplan_add_benchmark(dynamics_bench dynamics_bench.cpp)
galvaplan_add_benchmark(simulation_bench simulation_bench.cpp)
find_package(Boost 1.71 REQUIRED)
target_link_libraries(simulation_bench PRIVATE Boost::headers)

galvaplan_add_benchmark(collocation_bench collocation_bench.cpp)
target_link_libraries(collocation_bench PRIVATE galvaplan::optimal_control)
target_compile_definitions(collocation_bench PRIVATE GALVAPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

galvaplan_add_benchmark(planner_bench planner_bench.cpp)
target_link_libraries(planner_bench PRIVATE galvaplan::planners)
target_compile_definitions(planner_bench PRIVATE GALVAPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

galvaplan_add_benchmark(control_bench control_bench.cpp)
target_link_libraries(control_bench PRIVATE galvaplan::control galvaplan::planners)
target_compile_definitions(control_bench PRIVATE GALVAPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

galvaplan_add_benchmark(route_bench route_bench.cpp)
target_link_libraries(route_bench PRIVATE galvaplan::planners)

galvaplan_add_benchmark(calibration_bench calibration_bench.cpp)
target_link_libraries(calibration_bench PRIVATE galvaplan::calibration)

galvaplan_add_benchmark(perfect_knowledge_bench perfect_knowledge_bench.cpp)
target_link_libraries(perfect_knowledge_bench PRIVATE galvaplan::control galvaplan::planners)
target_compile_definitions(perfect_knowledge_bench PRIVATE GALVAPLAN_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
