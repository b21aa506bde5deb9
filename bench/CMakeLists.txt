# Google Benchmark micro-benchmarks; speeds are reported, never asserted.
file(GLOB REFOLD_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cc)
foreach(src ${REFOLD_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(${name} PRIVATE benchmark::benchmark_main)
  foreach(lib refold_core refold_render refold_manip refold_sim refold_data refold_perception
              refold_nn refold_estimate refold_predict refold_correct refold_eval)
    if(TARGET ${lib})
      target_link_libraries(${name} PRIVATE ${lib})
    endif()
  endforeach()
endforeach()
