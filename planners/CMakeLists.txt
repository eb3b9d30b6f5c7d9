# OMPL 1.5 (Debian's libompl-dev); its CMake config also needs Boost's serialization,
# filesystem and system libraries (scripts/install-deps.sh installs them).
find_package(ompl REQUIRED)

add_library(galvaplan_planners
  src/field_ramp.cpp
  src/kinodynamic_planner.cpp
  src/ompl_messages.cpp
  src/pipeline.cpp
  src/planning_space.cpp
  src/samplers.cpp
)
add_library(galvaplan::planners ALIAS galvaplan_planners)
target_include_directories(galvaplan_planners PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
# OMPL stays private: no OMPL type appears in a public header.
target_include_directories(galvaplan_planners SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
target_link_libraries(galvaplan_planners PUBLIC galvaplan::model galvaplan::optimal_control
                      PRIVATE ${OMPL_LIBRARIES} $<BUILD_INTERFACE:galvaplan_warnings>)
set_target_properties(galvaplan_planners PROPERTIES EXPORT_NAME planners)
install(TARGETS galvaplan_planners EXPORT galvaplanTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
