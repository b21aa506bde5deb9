# module eval: the experiments of the paper's tables. This file holds Table IV (trajectory
# correction, docs/correction.md); other evaluations live with their modules.
add_library(refold_eval correction.cc)
target_link_libraries(refold_eval PUBLIC refold_correct refold_data)
refold_use_torch_pch(refold_eval)
