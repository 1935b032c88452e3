# The Python client (issue 10). Its protobuf/gRPC stubs are generated from
# proto/ at build time into ${CMAKE_CURRENT_BINARY_DIR}/gen (never
# committed), with Debian's protoc and grpc_python_plugin (package
# protobuf-compiler-grpc), which match python3-protobuf 3.21 and
# python3-grpcio 1.51. The pytest run against the real services is a CTest
# test when tests are built.

# Debian's interpreter, where python3-grpcio and friends are installed (a
# python3 earlier on PATH, e.g. pyenv's, does not have them).
set(TOONSTYLE_PYTHON3 /usr/bin/python3 CACHE FILEPATH
    "python3 with python3-grpcio, python3-protobuf, python3-numpy, python3-pytest")
find_program(TOONSTYLE_GRPC_PYTHON_PLUGIN grpc_python_plugin REQUIRED)

set(gen ${CMAKE_CURRENT_BINARY_DIR}/gen)
set(proto_root ${PROJECT_SOURCE_DIR}/proto)
set(inputs)
set(outputs ${gen}/toonstyle/v1/__init__.py)
foreach(name common extractor model renderer)
  list(APPEND inputs ${proto_root}/toonstyle/v1/${name}.proto)
  list(APPEND outputs ${gen}/toonstyle/v1/${name}_pb2.py ${gen}/toonstyle/v1/${name}_pb2_grpc.py)
endforeach()
add_custom_command(OUTPUT ${outputs}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${gen}/toonstyle/v1
  COMMAND ${Protobuf_PROTOC_EXECUTABLE} -I${proto_root} --python_out=${gen}
          --grpc_out=${gen} --plugin=protoc-gen-grpc=${TOONSTYLE_GRPC_PYTHON_PLUGIN} ${inputs}
  COMMAND ${CMAKE_COMMAND} -E touch ${gen}/toonstyle/v1/__init__.py
  DEPENDS ${inputs}
  COMMENT "Generating the Python stubs of toonstyle.v1"
  VERBATIM)
add_custom_target(toonstyle_python_stubs ALL DEPENDS ${outputs})

if(PROJECT_IS_TOP_LEVEL AND BUILD_TESTING)
  # The tests start these binaries; building the stubs target builds them.
  add_dependencies(toonstyle_python_stubs toonstyle-extractor toonstyle-model toonstyle-renderer)
  add_test(NAME toonstyle_python_client_test
    COMMAND ${TOONSTYLE_PYTHON3} -m pytest -q -p no:cacheprovider -rs
            ${CMAKE_CURRENT_SOURCE_DIR}/tests)
  set_tests_properties(toonstyle_python_client_test PROPERTIES
    TIMEOUT 120
    ENVIRONMENT "PYTHONDONTWRITEBYTECODE=1;TOONSTYLE_PYTHON_STUBS=${gen};TOONSTYLE_DEFAULT_SHARED_DIR=${TOONSTYLE_DEFAULT_SHARED_DIR};TOONSTYLE_EXTRACTOR_BIN=$<TARGET_FILE:toonstyle-extractor>;TOONSTYLE_MODEL_BIN=$<TARGET_FILE:toonstyle-model>;TOONSTYLE_RENDERER_BIN=$<TARGET_FILE:toonstyle-renderer>")
endif()
