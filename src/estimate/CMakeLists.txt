# module estimate: VtM net, its training, refinement and the online tracker (docs/estimation.md).
# Refinement and the tracker are plain C++; the net and training need refold_nn (LibTorch).
set(REFOLD_ESTIMATE_SOURCES gaussian_mesh.cc refine.cc tracker.cc)
# the refinement hot loop: let the compiler vectorize the float reductions and the sqrt
set_source_files_properties(refine.cc PROPERTIES COMPILE_OPTIONS
  "-O3;-fno-math-errno;-fno-trapping-math;-fassociative-math;-fno-signed-zeros")
add_library(refold_estimate ${REFOLD_ESTIMATE_SOURCES})
target_link_libraries(refold_estimate PUBLIC refold_core)

set(REFOLD_ESTIMATE_TESTS test/gaussian_mesh_test.cc test/refine_test.cc test/tracker_test.cc)
refold_add_test(estimate_test SOURCES ${REFOLD_ESTIMATE_TESTS} LIBS refold_estimate)
