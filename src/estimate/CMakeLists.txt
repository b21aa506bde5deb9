# module estimate: VtM net, its training, refinement and the online tracker (docs/estimation.md).
# Refinement and the tracker are plain C++; the net, training and the estimator need refold_nn
# (LibTorch), refold_perception and refold_data, and are built when those targets exist.
set(REFOLD_ESTIMATE_SOURCES gaussian_mesh.cc refine.cc tracker.cc point_fit.cc point_grid.cc)
set(REFOLD_ESTIMATE_TESTS test/gaussian_mesh_test.cc test/refine_test.cc test/tracker_test.cc
    test/point_fit_test.cc test/point_grid_test.cc)
set(REFOLD_ESTIMATE_TORCH OFF)
if(TARGET refold_nn AND TARGET refold_perception AND TARGET refold_data)
  set(REFOLD_ESTIMATE_TORCH ON)
  list(APPEND REFOLD_ESTIMATE_SOURCES vtm.cc train.cc estimator.cc heading_sweep.cc rgbd_pipeline.cc)
  list(APPEND REFOLD_ESTIMATE_TESTS test/vtm_test.cc test/train_test.cc test/heading_sweep_test.cc
       test/rgbd_pipeline_test.cc)
endif()
# the refinement hot loop: let the compiler vectorize the float reductions and the sqrt
set_source_files_properties(refine.cc PROPERTIES COMPILE_OPTIONS
  "-O3;-fno-math-errno;-fno-trapping-math;-fassociative-math;-fno-signed-zeros")
add_library(refold_estimate ${REFOLD_ESTIMATE_SOURCES})
target_link_libraries(refold_estimate PUBLIC refold_core)
if(REFOLD_ESTIMATE_TORCH)
  target_link_libraries(refold_estimate PUBLIC refold_nn refold_perception refold_data)
  target_compile_definitions(refold_estimate PUBLIC REFOLD_HAVE_VTM=1)
  refold_use_torch_pch(refold_estimate)
  # refine.cc has its own flags, so it cannot share the precompiled header
  set_source_files_properties(refine.cc gaussian_mesh.cc tracker.cc point_fit.cc point_grid.cc PROPERTIES SKIP_PRECOMPILE_HEADERS ON)
endif()

refold_add_test(estimate_test SOURCES ${REFOLD_ESTIMATE_TESTS} LIBS refold_estimate)
if(REFOLD_ESTIMATE_TORCH)
  refold_use_torch_pch(estimate_test)
endif()
