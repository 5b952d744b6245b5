# The Python client (client/python) against real vigild, vigil-worker and
# vigil binaries. Needs /usr/bin/python3 with grpcio and grpc_tools (Debian
# python3-grpcio, python3-grpc-tools, grpc-proto); the test generates its
# stubs into a temporary folder, so nothing is built for it here.
add_test(NAME python_client
         COMMAND /usr/bin/python3 -m unittest -v tests/python/test_client.py
         WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
set_tests_properties(python_client PROPERTIES
  TIMEOUT 300
  # PYTHONDONTWRITEBYTECODE: no __pycache__ left in the source tree.
  ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1;VIGILD=$<TARGET_FILE:vigild>;VIGIL_WORKER=$<TARGET_FILE:vigil-worker>;VIGIL_CLI=$<TARGET_FILE:vigil>;VIGIL_SHARED_MAPS_DIR=${VIGIL_SHARED_MAPS_DIR};VIGIL_PROTO_DIR=${CMAKE_SOURCE_DIR}/proto")
