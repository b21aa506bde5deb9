add_library(refold_core
  atomic_file.cc clock.cc grid.cc input_file.cc metrics.cc normalize.cc npy.cc output_set.cc parallel.cc ply.cc progress.cc rng.cc springs.cc
  sequence.cc stats.cc
  symmetry.cc
  voxel.cc)
target_include_directories(refold_core PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(refold_core PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads)

refold_add_test(core_test
  SOURCES test/grid_test.cc test/symmetry_test.cc test/springs_test.cc test/normalize_test.cc
          test/voxel_test.cc test/metrics_test.cc test/ply_test.cc test/npy_test.cc
          test/rng_test.cc test/enum_names_test.cc test/stats_test.cc test/clock_test.cc test/atomic_file_test.cc test/output_set_test.cc test/input_file_test.cc test/parallel_test.cc
  LIBS refold_core)
