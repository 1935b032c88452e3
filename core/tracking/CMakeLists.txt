# toonstyle::tracking: cartoon clip + keyframe annotations -> 17 key points
# per frame (issue 9): the annotations and their JSON format, the tracker
# registry, the interpolate and Lucas-Kanade baselines, the contour tracker.
toonstyle_add_library(tracking
  SOURCES annotations.cc tracker.cc interpolate_tracker.cc lk_tracker.cc video_clip.cc overlay.cc
    contour_spline.cc contour_image.cc contour_limb.cc contour_energy.cc contour_keypoints.cc
    contour_propagate.cc bone_search.cc contour_tracker.cc
  PUBLIC_DEPS toonstyle::skeleton Eigen3::Eigen absl::status absl::statusor ${OpenCV_LIBS}
  PRIVATE_DEPS absl::strings absl::str_format nlohmann_json::nlohmann_json
    opencv_video)  # calcOpticalFlowPyrLK (imported by find_package(OpenCV) though not a listed component)
target_include_directories(toonstyle_tracking PUBLIC ${OpenCV_INCLUDE_DIRS})
