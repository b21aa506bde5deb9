# module data: sequence HDF5 I/O, the dataset store, generation, loaders (docs/data-format.md)
set(REFOLD_DATA_SOURCES h5.cc sequence_io.cc)
add_library(refold_data ${REFOLD_DATA_SOURCES})
target_include_directories(refold_data PUBLIC ${HDF5_INCLUDE_DIRS})
target_link_libraries(refold_data PUBLIC refold_core refold_manip nlohmann_json::nlohmann_json
                      ${HDF5_C_LIBRARIES} Threads::Threads)

refold_add_test(data_test SOURCES test/sequence_io_test.cc LIBS refold_data)
