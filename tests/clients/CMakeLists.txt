# The Python client (clients/python/) against a real `bodhi serve` on whatever GL device there is
# (llvmpipe in CI), with Debian's python3 (python3-numpy, python3-websockets, python3-pil,
# python3-pytest). bodhi_exr_tool is the OpenEXR reference its EXR reader is compared with.
add_executable(bodhi_exr_tool exr_tool.cpp)
target_link_libraries(bodhi_exr_tool PRIVATE bodhi_codec bodhi_warnings OpenEXR::OpenEXR)

set(BODHI_PYTEST /usr/bin/python3 -m pytest -q -p no:cacheprovider)
set(BODHI_PYTEST_ENV
  "BODHI_BIN=$<TARGET_FILE:bodhi>"
  "BODHI_EXR_TOOL=$<TARGET_FILE:bodhi_exr_tool>"
  "PYTHONDONTWRITEBYTECODE=1")
# Every stage bit for bit against OpenEXR, errors, sessions, the examples, the OpenAPI paths.
add_test(NAME python_client_against_a_real_server
  COMMAND ${BODHI_PYTEST} ${CMAKE_CURRENT_SOURCE_DIR}/python_client_test.py)
# `pip install ./clients/python` into a scratch virtual environment (no network: Debian's
# setuptools, --no-build-isolation), then the package imports from there.
add_test(NAME python_client_installs_with_pip
  COMMAND ${BODHI_PYTEST} ${CMAKE_CURRENT_SOURCE_DIR}/python_install_test.py)
set_tests_properties(python_client_against_a_real_server python_client_installs_with_pip
  PROPERTIES TIMEOUT 90 ENVIRONMENT "${BODHI_PYTEST_ENV}")
set_tests_properties(python_client_against_a_real_server PROPERTIES RUN_SERIAL TRUE)
