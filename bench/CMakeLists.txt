# Google Benchmark programs. Report ratios against a baseline measured in the same run.
function(galvaplan_add_benchmark name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE galvaplan::model benchmark::benchmark galvaplan_warnings)
endfunction()

galvaplan_add_benchmark(dynamics_bench dynamics_bench.cpp)
