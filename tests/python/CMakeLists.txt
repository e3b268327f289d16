# The Python package of deploy/python (navrl: networks in PyTorch, experience logs as numpy),
# tested with unittest by Debian's interpreter (NAVRL_PYTHON3, tests/CMakeLists.txt):
# python3-torch and python3-numpy are Debian packages.

function(navrl_python_test name script timeout)
  add_test(NAME ${name} COMMAND ${NAVRL_PYTHON3} -m unittest -v ${script}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(${name} PROPERTIES TIMEOUT ${timeout} ENVIRONMENT
      "PYTHONPATH=${PROJECT_SOURCE_DIR}/deploy/python;NAVRL_BINARY=$<TARGET_FILE:navrl>;OMP_NUM_THREADS=1;PYTHONDONTWRITEBYTECODE=1")
endfunction()

navrl_python_test(python_cdr test_cdr 60)
navrl_python_test(python_policy_file test_policy_file 120)
navrl_python_test(python_log test_log 60)
# A short `navrl train --record` run read back and compared with `navrl log info/export`.
navrl_python_test(python_recorded_log test_recorded_log 300)
# The Python forward pass against `navrl export`'s samples.npz of the reference policy.
navrl_python_test(python_forward_export test_forward_export 300)
