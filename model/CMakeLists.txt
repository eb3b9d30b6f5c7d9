add_library(galvaplan_model
  src/analysis.cpp
  src/cell_parameters.cpp
  src/dynamics.cpp
  src/ludloff_forces.cpp
  src/ludloff_geometry.cpp
)
add_library(galvaplan::model ALIAS galvaplan_model)
target_include_directories(galvaplan_model PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:include>)
target_link_libraries(galvaplan_model PUBLIC Eigen3::Eigen PRIVATE galvaplan_warnings)
target_compile_features(galvaplan_model PUBLIC cxx_std_20)
set_target_properties(galvaplan_model PROPERTIES OUTPUT_NAME galvaplan_model)
