# module correct: trajectory optimization through the predictor, the online
# estimation-prediction-correction controller, the disturbance scenarios (docs/correction.md)
add_library(refold_correct scenario.cc sensor.cc optimize.cc controller.cc rgbd_estimator.cc tracking_estimator.cc
            calibration.cc sim_planner.cc)
target_link_libraries(refold_correct PUBLIC refold_predict refold_estimate refold_sim
                      refold_perception refold_manip refold_core)
refold_use_torch_pch(refold_correct)

refold_add_test(correct_test
  SOURCES test/scenario_test.cc test/optimize_test.cc test/controller_test.cc test/calibration_test.cc
          test/sim_planner_test.cc test/tracking_estimator_test.cc
  LIBS refold_correct)
refold_use_torch_pch(correct_test)
