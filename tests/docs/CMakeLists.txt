# The doc test: every ```sh example of README.md runs (tests/docs/readme_examples.py
# describes the rules and the markers). It flies the README's scenarios: e2e.
if(NOT Python3_Interpreter_FOUND)
  message(WARNING "no Python 3: the README doc test (readme_examples) is not registered")
  return()
endif()
add_test(NAME readme_examples
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/readme_examples.py
    --readme ${TRNSIM_SOURCE_ROOT}/README.md --cli $<TARGET_FILE:trnsim>
    --source-dir ${TRNSIM_SOURCE_ROOT} --build-dir ${CMAKE_BINARY_DIR})
# The longest test (about 3 min): first when CTest has no timing history.
set_tests_properties(readme_examples PROPERTIES LABELS e2e TIMEOUT 3600 COST 1000)
