# module sim: XPBD cloth simulator (docs/simulator.md, docs/materials.md)
add_library(refold_sim collision.cc material.cc model.cc run.cc state.cc step.cc textile.cc)
target_link_libraries(refold_sim PUBLIC refold_core refold_manip)
# -O3 vectorizes the per-vertex loops; -fno-math-errno lets sqrt inline. Neither changes results
# between runs (no -ffast-math: the order of float operations stays as written).
target_compile_options(refold_sim PRIVATE -O3 -fno-math-errno)

refold_add_test(sim_test
  SOURCES test/collision_test.cc test/constraints_test.cc test/model_test.cc test/physics_test.cc test/run_test.cc
          test/textile_test.cc
  LIBS refold_sim)
