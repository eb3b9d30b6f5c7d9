add_executable(galvaplan_cli
  src/main.cpp
  src/atomic_file.cpp
  src/cell_options.cpp
  src/profile_command.cpp
)
set_target_properties(galvaplan_cli PROPERTIES OUTPUT_NAME galvaplan)
target_link_libraries(galvaplan_cli PRIVATE galvaplan::model CLI11::CLI11 nlohmann_json::nlohmann_json
                                            galvaplan_warnings)
install(TARGETS galvaplan_cli RUNTIME DESTINATION bin)
