add_library(refold_render render.cc plot.cc)
target_link_libraries(refold_render PUBLIC refold_core ${OpenCV_LIBS})
target_include_directories(refold_render PUBLIC ${OpenCV_INCLUDE_DIRS})

refold_add_test(render_test SOURCES test/render_test.cc test/plot_test.cc LIBS refold_render)
