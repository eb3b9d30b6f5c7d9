find_package(NLopt REQUIRED)
add_library(galvaplan_calibration
  src/calibration.cpp
  src/track.cpp
)
add_library(galvaplan::calibration ALIAS galvaplan_calibration)
target_include_directories(galvaplan_calibration PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
find_package(Threads REQUIRED)
target_link_libraries(galvaplan_calibration PUBLIC galvaplan::model
                      PRIVATE NLopt::nlopt Threads::Threads $<BUILD_INTERFACE:galvaplan_warnings>)
target_compile_features(galvaplan_calibration PUBLIC cxx_std_20)
set_target_properties(galvaplan_calibration PROPERTIES OUTPUT_NAME galvaplan_calibration)
set_target_properties(galvaplan_calibration PROPERTIES EXPORT_NAME calibration)
install(TARGETS galvaplan_calibration EXPORT galvaplanTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
