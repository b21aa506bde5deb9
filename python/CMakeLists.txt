# The `refold` Python package (docs/python.md): build/python/refold, importable with
# PYTHONPATH=build/python. Built when pybind11 is installed (scripts/setup.sh installs it).
# NO_EXTRAS: no link-time optimization (a minute of serial linking for no measured gain)
pybind11_add_module(_refold MODULE NO_EXTRAS src/module.cc src/convert.cc src/sim_py.cc src/learn_py.cc
                    src/correct_py.cc src/data_py.cc src/perception_py.cc src/train_py.cc)
target_link_libraries(_refold PRIVATE refold_correct refold_data refold_estimate refold_predict refold_sim
                                      refold_manip refold_core)
set(REFOLD_PY_DIR ${PROJECT_BINARY_DIR}/python/refold)
set_target_properties(_refold PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${REFOLD_PY_DIR})
configure_file(refold/__init__.py ${REFOLD_PY_DIR}/__init__.py COPYONLY)
configure_file(refold/env.py ${REFOLD_PY_DIR}/env.py COPYONLY)

# pytest (python3-pytest), -p no:cacheprovider: nothing written into the source tree
add_test(NAME python_bindings
         COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/tests)
set_tests_properties(python_bindings PROPERTIES
  ENVIRONMENT "PYTHONPATH=${PROJECT_BINARY_DIR}/python;REFOLD_SOURCE_DIR=${PROJECT_SOURCE_DIR};REFOLD_CLI=$<TARGET_FILE:refold>")
