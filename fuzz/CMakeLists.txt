# libFuzzer harnesses of the readers (docs/reliability.md), built only with -DREFOLD_FUZZ=ON
# and clang; scripts/fuzz.sh configures build-fuzz, writes the seed corpora and runs them.
# Each harness compiles the reader sources it needs rather than whole libraries, so no
# LibTorch code is built or linked except by the model-folder harness.
function(refold_add_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${F_SOURCES})
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/src ${PROJECT_SOURCE_DIR})
  target_link_libraries(${name} PRIVATE ${F_LIBS} nlohmann_json::nlohmann_json)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

set(src ${PROJECT_SOURCE_DIR}/src)
refold_add_fuzzer(ply_fuzz SOURCES ply_fuzz.cc LIBS refold_core)
refold_add_fuzzer(npy_fuzz SOURCES npy_fuzz.cc LIBS refold_core)
refold_add_fuzzer(rgbd_fuzz SOURCES rgbd_fuzz.cc LIBS refold_perception)
# motions_json.cc includes predictor.h for the HandMotions type only: LibTorch headers, no code
refold_add_fuzzer(motions_fuzz SOURCES motions_fuzz.cc ${src}/predict/motions_json.cc
                  LIBS refold_core torch)
refold_add_fuzzer(h5_fuzz SOURCES h5_fuzz.cc ${src}/data/h5.cc ${src}/data/h5_global_heap.cc
                  ${src}/data/h5_object_header.cc ${src}/data/h5_raw.cc
                  ${src}/data/sequence_io.cc ${src}/data/store.cc LIBS refold_core ${HDF5_C_LIBRARIES})
target_include_directories(h5_fuzz PRIVATE ${HDF5_INCLUDE_DIRS})
refold_add_fuzzer(model_fuzz SOURCES model_fuzz.cc ${src}/predict/config.cc
                  ${src}/estimate/vtm.cc LIBS refold_nn)
