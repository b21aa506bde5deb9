# Every *_cmd.cc file here adds its subcommands through a static CommandRegistrar.
file(GLOB REFOLD_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(refold ${REFOLD_CLI_SOURCES})
target_include_directories(refold PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(refold PRIVATE CLI11::CLI11 nlohmann_json::nlohmann_json Threads::Threads)
foreach(lib refold_core refold_render refold_manip refold_sim refold_data refold_perception
            refold_nn refold_estimate refold_predict refold_correct refold_eval)
  if(TARGET ${lib})
    target_link_libraries(refold PRIVATE ${lib})
  endif()
endforeach()
set_target_properties(refold PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

# CLI tests (test/*_cli_test.sh) run the built program and check outputs, exit codes, messages.
file(GLOB REFOLD_CLI_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test/*_cli_test.sh)
foreach(t ${REFOLD_CLI_TESTS})
  get_filename_component(name ${t} NAME_WE)
  add_test(NAME ${name} COMMAND bash ${t} $<TARGET_FILE:refold>)
  set_tests_properties(${name} PROPERTIES ENVIRONMENT "REFOLD_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endforeach()
