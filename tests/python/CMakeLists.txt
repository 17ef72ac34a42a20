# The Python client's tests (python/demd, tests/python/*.py): pytest against a real demd that
# conftest.py starts on a free loopback port. Included by tests/CMakeLists.txt. Needs Debian's
# python3-pytest, python3-requests, python3-numpy, python3-pandas, python3-h5py, python3-xarray,
# python3-tqdm and python3-jsonschema (scripts/setup.sh).
if(TARGET demd)
  add_test(NAME python_client
           COMMAND /usr/bin/python3 -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_LIST_DIR})
  set_tests_properties(python_client PROPERTIES
                       TIMEOUT 600
                       ENVIRONMENT "DEMD_BIN=$<TARGET_FILE:demd>;PYTHONDONTWRITEBYTECODE=1")
endif()
