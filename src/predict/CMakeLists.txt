# module predict: the shape-transition net (paper §V), its training, rollouts for the corrector,
# the Table III evaluation (docs/predictor.md)
add_library(refold_predict config.cc net.cc predictor.cc examples.cc train.cc evaluate.cc
            bench.cc motions_json.cc)
target_link_libraries(refold_predict PUBLIC refold_nn refold_data refold_core)
refold_use_torch_pch(refold_predict)

refold_add_test(predict_test SOURCES test/predict_test.cc LIBS refold_predict)
refold_use_torch_pch(predict_test)
refold_add_test(motions_json_test SOURCES test/motions_json_test.cc LIBS refold_predict)
refold_use_torch_pch(motions_json_test)
