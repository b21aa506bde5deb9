# module perception: camera + table calibration, synthetic RGBD, GrabCut segmentation, point
# clouds, voxel input, training-time occlusion and augmentation (docs/perception.md).
add_library(refold_perception
  bench.cc calibrate.cc camera.cc image_io.cc raster.cc rgbd_render.cc scene.cc segment.cc
  training_input.cc voxel_input.cc)
target_include_directories(refold_perception PUBLIC ${PROJECT_SOURCE_DIR}/src ${OpenCV_INCLUDE_DIRS})
target_link_libraries(refold_perception PUBLIC refold_core ${OpenCV_LIBS} nlohmann_json::nlohmann_json)

refold_add_test(perception_test
  SOURCES test/camera_test.cc test/render_test.cc test/segment_test.cc test/calibrate_test.cc
          test/training_input_test.cc test/test_scenes.cc
  LIBS refold_perception)
