# module eval: the experiments: one fold run end to end with its log and pictures (fold.h,
# fold_pictures.h), Table IV (trajectory correction, docs/correction.md) and the simulator soak
# (docs/reliability.md).
add_library(refold_eval fold.cc fold_pictures.cc demo.cc paths.cc estimation.cc prediction.cc
            correction.cc fabrics.cc soak.cc)
target_link_libraries(refold_eval PUBLIC refold_correct refold_data refold_render)
refold_use_torch_pch(refold_eval)
# the soak uses no torch: compiled without its precompiled header
set_source_files_properties(soak.cc PROPERTIES SKIP_PRECOMPILE_HEADERS ON)

refold_add_test(soak_test SOURCES test/soak_test.cc LIBS refold_eval)
refold_add_test(eval_test SOURCES test/fold_settings_test.cc test/fabrics_test.cc LIBS refold_eval)
refold_use_torch_pch(eval_test)
# paths.cc knows where the source tree (and its committed models/) is; it includes no torch
set_source_files_properties(paths.cc PROPERTIES SKIP_PRECOMPILE_HEADERS ON
  COMPILE_DEFINITIONS "REFOLD_SOURCE_ROOT=\"${PROJECT_SOURCE_DIR}\"")
