# Small programs using the library API the way a user's code would.
add_executable(weave_speed weave_speed.cpp)
target_link_libraries(weave_speed PRIVATE galvaplan::galvaplan galvaplan_warnings)
