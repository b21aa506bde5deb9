add_library(refold_manip manipulation.cc)
target_link_libraries(refold_manip PUBLIC refold_core)

refold_add_test(manip_test SOURCES test/manipulation_test.cc LIBS refold_manip)
