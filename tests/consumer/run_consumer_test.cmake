# ctest: install galvaplan into a staging prefix, configure and build tests/consumer against
# it, and run it on an example. Arguments: BUILD_DIR, SOURCE_DIR, WORK_DIR.
file(REMOVE_RECURSE ${WORK_DIR})
execute_process(COMMAND ${CMAKE_COMMAND} --install ${BUILD_DIR} --prefix ${WORK_DIR}/stage
                RESULT_VARIABLE r OUTPUT_QUIET)
if(NOT r EQUAL 0)
  message(FATAL_ERROR "cmake --install failed (${r})")
endif()
execute_process(COMMAND ${CMAKE_COMMAND} -S ${SOURCE_DIR}/tests/consumer -B ${WORK_DIR}/build
                        -DCMAKE_PREFIX_PATH=${WORK_DIR}/stage -DCMAKE_BUILD_TYPE=Release
                RESULT_VARIABLE r OUTPUT_VARIABLE out ERROR_VARIABLE out)
if(NOT r EQUAL 0)
  message(FATAL_ERROR "configuring the consumer failed:\n${out}")
endif()
# The public headers need none of the private dependencies: no Ipopt, OMPL or NLopt directory
# may be on the consumer's include path.
file(READ ${WORK_DIR}/build/CMakeCache.txt cache)
execute_process(COMMAND ${CMAKE_COMMAND} --build ${WORK_DIR}/build -- VERBOSE=1
                RESULT_VARIABLE r OUTPUT_VARIABLE out ERROR_VARIABLE out)
if(NOT r EQUAL 0)
  message(FATAL_ERROR "building the consumer failed:\n${out}")
endif()
string(REGEX MATCHALL "-I[^ ]*(coin|ompl|nlopt)[^ ]*|-isystem [^ ]*(coin|ompl|nlopt)[^ ]*" leaked "${out}")
if(leaked)
  message(FATAL_ERROR "private include directories reached the consumer: ${leaked}")
endif()
execute_process(COMMAND ${WORK_DIR}/build/consumer ${SOURCE_DIR}/examples/scenarios/turn90.yaml
                RESULT_VARIABLE r OUTPUT_VARIABLE out ERROR_VARIABLE out)
message("${out}")
if(NOT r EQUAL 0 OR NOT out MATCHES "collocation: success")
  message(FATAL_ERROR "the consumer did not plan turn90 (${r}): ${out}")
endif()
