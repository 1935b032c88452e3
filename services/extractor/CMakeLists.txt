# toonstyle-extractor: toonstyle.v1.Extractor (motion import, clip
# tracking). The handler logic is a library so that unit tests can use it.
add_library(toonstyle_extractor_lib clip_extraction.cc extractor_service.cc
  keypoint_import.cc motion_import.cc)
target_link_libraries(toonstyle_extractor_lib
  PUBLIC toonstyle::service_common toonstyle::skeleton toonstyle::io toonstyle::tracking
         ${OpenCV_LIBS} nlohmann_json::nlohmann_json
  PRIVATE toonstyle::warnings toonstyle::sanitizers)
target_include_directories(toonstyle_extractor_lib PUBLIC ${OpenCV_INCLUDE_DIRS})

add_executable(toonstyle-extractor main.cc)
target_link_libraries(toonstyle-extractor PRIVATE toonstyle_extractor_lib
  toonstyle::warnings toonstyle::sanitizers)
