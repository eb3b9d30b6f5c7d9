# libFuzzer targets (clang only): configured by `make fuzz` with -DGALVAPLAN_FUZZ=ON.
foreach(fuzzer scenario_fuzzer schedule_fuzzer)
  add_executable(${fuzzer} ${fuzzer}.cpp)
  target_link_libraries(${fuzzer} PRIVATE galvaplan::model)
  target_link_options(${fuzzer} PRIVATE -fsanitize=fuzzer)
endforeach()
