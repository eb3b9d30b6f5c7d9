add_executable(galvaplan_cli
  src/main.cpp
  src/atomic_file.cpp
  src/calibrate_command.cpp
  src/cell_options.cpp
  src/inputs.cpp
  src/outputs.cpp
  src/plan_command.cpp
  src/plotting.cpp
  src/profile_command.cpp
  src/reproduce_command.cpp
  src/simulate_command.cpp
  src/staged_directory.cpp
  src/track_command.cpp
  src/uturn_command.cpp
  src/verify_command.cpp
)
target_compile_definitions(galvaplan_cli PRIVATE
  GALVAPLAN_SOURCE_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts")
set_target_properties(galvaplan_cli PROPERTIES OUTPUT_NAME galvaplan)
target_link_libraries(galvaplan_cli PRIVATE galvaplan::model galvaplan::optimal_control galvaplan::planners galvaplan::control galvaplan::calibration CLI11::CLI11 nlohmann_json::nlohmann_json
                                            galvaplan_warnings)
install(TARGETS galvaplan_cli RUNTIME DESTINATION bin)
install(FILES ${PROJECT_SOURCE_DIR}/scripts/plot_figure.py ${PROJECT_SOURCE_DIR}/scripts/plot_plan.py
              ${PROJECT_SOURCE_DIR}/scripts/plot_track.py ${PROJECT_SOURCE_DIR}/scripts/plot_fit.py
        DESTINATION share/galvaplan)
