# module data: sequence HDF5 I/O, the dataset store, generation, loaders (docs/data-format.md)
set(REFOLD_DATA_SOURCES h5.cc h5_raw.cc h5_global_heap.cc h5_object_header.cc sequence_io.cc store.cc check.cc corners.cc loader.cc)
set(REFOLD_DATA_TESTS test/sequence_io_test.cc test/store_test.cc test/corners_test.cc
    test/loader_test.cc)
# generation needs the simulator; the storage half builds without it
if(TARGET refold_sim)
  list(APPEND REFOLD_DATA_SOURCES generate.cc)
  list(APPEND REFOLD_DATA_TESTS test/generate_test.cc)
endif()
add_library(refold_data ${REFOLD_DATA_SOURCES})
target_include_directories(refold_data PUBLIC ${HDF5_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})
target_link_libraries(refold_data PUBLIC refold_core refold_manip nlohmann_json::nlohmann_json
                      ${HDF5_C_LIBRARIES} ${OpenCV_LIBS} Threads::Threads)
if(TARGET refold_sim)
  target_link_libraries(refold_data PUBLIC refold_sim)
endif()

refold_add_test(data_test SOURCES ${REFOLD_DATA_TESTS} LIBS refold_data)
