# What the command's subcommands and the Python module share: the plan outputs (summary.json,
# trajectory.csv, plot.png), atomic files and the plotting scripts.
add_library(galvaplan_cli_support STATIC
  src/atomic_file.cpp
  src/cleanup.cpp
  src/outputs.cpp
  src/plotting.cpp
  src/staged_directory.cpp
)
target_include_directories(galvaplan_cli_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_compile_definitions(galvaplan_cli_support PRIVATE
  GALVAPLAN_SOURCE_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts")
target_link_libraries(galvaplan_cli_support PUBLIC galvaplan::model nlohmann_json::nlohmann_json
                      PRIVATE galvaplan_warnings)

add_executable(galvaplan_cli
  src/main.cpp
  src/calibrate_command.cpp
  src/cell_options.cpp
  src/inputs.cpp
  src/plan_command.cpp
  src/profile_command.cpp
  src/reproduce_command.cpp
  src/simulate_command.cpp
  src/track_command.cpp
  src/uturn_command.cpp
  src/verify_command.cpp
)
target_compile_definitions(galvaplan_cli PRIVATE
  GALVAPLAN_SOURCE_SCRIPTS_DIR="${PROJECT_SOURCE_DIR}/scripts")
set_target_properties(galvaplan_cli PROPERTIES OUTPUT_NAME galvaplan)
target_link_libraries(galvaplan_cli PRIVATE galvaplan_cli_support galvaplan::model galvaplan::optimal_control galvaplan::planners galvaplan::control galvaplan::calibration CLI11::CLI11 nlohmann_json::nlohmann_json
                                            galvaplan_warnings)
install(TARGETS galvaplan_cli RUNTIME DESTINATION bin)
install(FILES ${PROJECT_SOURCE_DIR}/scripts/plot_figure.py ${PROJECT_SOURCE_DIR}/scripts/plot_plan.py
              ${PROJECT_SOURCE_DIR}/scripts/plot_track.py ${PROJECT_SOURCE_DIR}/scripts/plot_fit.py
        DESTINATION share/galvaplan)
