# The Python client (client/python) against real vigild, vigil-worker and
# vigil binaries. python_install builds the package into a venv in this
# build folder, offline, as the README says (Debian python3-venv,
# python3-setuptools, python3-wheel, python3-grpcio, python3-grpc-tools);
# the other tests run in that venv (fixture python_venv), with
# python3-pandas and python3-optuna from Debian through the venv's system
# site-packages.
set(VIGIL_PY_VENV ${CMAKE_CURRENT_BINARY_DIR}/venv)
# PYTHONDONTWRITEBYTECODE: no __pycache__ left in the source tree.
set(VIGIL_PY_ENV
  "PYTHONDONTWRITEBYTECODE=1;VIGILD=$<TARGET_FILE:vigild>;VIGIL_WORKER=$<TARGET_FILE:vigil-worker>;VIGIL_CLI=$<TARGET_FILE:vigil>;VIGIL_SHARED_MAPS_DIR=${VIGIL_SHARED_MAPS_DIR};VIGIL_PY_VENV=${VIGIL_PY_VENV};MPLBACKEND=Agg")

add_test(NAME python_install
         COMMAND /usr/bin/python3 -m unittest -v test_install
         WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
set_tests_properties(python_install PROPERTIES TIMEOUT 600 FIXTURES_SETUP python_venv ENVIRONMENT "${VIGIL_PY_ENV}")

# Each file of tests/python (run from there, so vigild_harness imports) in
# the venv.
foreach(name client table example optuna calibration)
  add_test(NAME python_${name}
           COMMAND ${VIGIL_PY_VENV}/bin/python -m unittest -v test_${name}
           WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(python_${name} PROPERTIES TIMEOUT 300 FIXTURES_REQUIRED python_venv
                       ENVIRONMENT "${VIGIL_PY_ENV}")
endforeach()
