# module eval: the experiments of the paper's tables. This file holds Table IV (trajectory
# correction, docs/correction.md) and the simulator soak (docs/reliability.md); other
# evaluations live with their modules.
add_library(refold_eval correction.cc soak.cc)
target_link_libraries(refold_eval PUBLIC refold_correct refold_data)
refold_use_torch_pch(refold_eval)
# the soak uses no torch: compiled without its precompiled header
set_source_files_properties(soak.cc PROPERTIES SKIP_PRECOMPILE_HEADERS ON)

refold_add_test(soak_test SOURCES test/soak_test.cc LIBS refold_eval)
