# The three gRPC services; each is a thin adapter over the core libraries.
add_subdirectory(common)
add_subdirectory(extractor)
add_subdirectory(renderer)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/model/CMakeLists.txt)
  add_subdirectory(model)
endif()
