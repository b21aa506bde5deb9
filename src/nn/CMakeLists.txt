# LibTorch support shared by the nets (docs/threading.md, docs/predictor.md).
# Debian's libtorch-dev installs its CMake config under /usr/lib/x86_64-linux-gnu/cmake/Torch.
find_package(Torch REQUIRED PATHS /usr/lib/x86_64-linux-gnu/cmake/Torch /usr/share/cmake/Torch)
# Torch's imported targets (torch, torch_cpu, c10, ...) are local to this directory; make them
# global so targets elsewhere (cli, bench) that link refold_nn resolve them.
get_directory_property(refold_torch_imported IMPORTED_TARGETS)
foreach(t ${refold_torch_imported})
  get_target_property(refold_is_global ${t} IMPORTED_GLOBAL)
  if(NOT refold_is_global)
    set_target_properties(${t} PROPERTIES IMPORTED_GLOBAL TRUE)
  endif()
endforeach()

add_library(refold_nn threading.cc checkpoint.cc training.cc)
target_include_directories(refold_nn PUBLIC ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(refold_nn PUBLIC refold_core torch nlohmann_json::nlohmann_json
                      PRIVATE ${CMAKE_DL_LIBS})
# One precompiled <torch/torch.h> for every torch-using target: refold_nn owns it, the others
# reuse it (same flags), so a file including torch costs seconds instead of ~20 s.
target_precompile_headers(refold_nn PRIVATE <torch/torch.h>)

# refold_use_torch_pch(TARGET): reuse refold_nn's precompiled torch header in TARGET. The header
# was compiled as position-independent library code (-fPIC); an executable's objects must be
# compiled the same way to use it (they link into a PIE executable as they are).
function(refold_use_torch_pch target)
  target_precompile_headers(${target} REUSE_FROM refold_nn)
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "EXECUTABLE")
    set_target_properties(${target} PROPERTIES POSITION_INDEPENDENT_CODE OFF)
    target_compile_options(${target} PRIVATE -fPIC)
  endif()
endfunction()

refold_add_test(nn_test SOURCES test/nn_test.cc LIBS refold_nn)
refold_use_torch_pch(nn_test)

# docs/threading.md measurements (not part of the program)
add_executable(nn_threading_probe tools/threading_probe.cc)
target_link_libraries(nn_threading_probe PRIVATE refold_nn)
refold_use_torch_pch(nn_threading_probe)
