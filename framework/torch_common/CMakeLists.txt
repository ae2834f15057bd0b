# torch_common: the paper's networks and Gaussian algebra, shared by the prior and agent plugins.
# A static library (hidden visibility) linked into each torch plugin; only those include torch.
# oneDNN (Debian libdnnl-dev) is the library LibTorch itself runs convolutions with; the image
# encoder calls it directly (onednn_encoder.h says why).
find_path(DNNL_INCLUDE_DIR oneapi/dnnl/dnnl.hpp REQUIRED)
find_library(DNNL_LIBRARY dnnl REQUIRED)
priorlab_add_plugin_core(priorlab_torch_common
  SOURCES networks.cpp gaussian.cpp observations.cpp threads.cpp onednn_encoder.cpp matmul_census.cpp byte_patches_avx512.cpp
          fused_adam.cpp task_pair.cpp demo_dataset.cpp
  LIBS ${TORCH_LIBRARIES} ${DNNL_LIBRARY} ${CMAKE_DL_LIBS} priorlab_demo_io)
target_include_directories(priorlab_torch_common PRIVATE ${DNNL_INCLUDE_DIR})
# Exported as priorlab::torch: the networks, Gaussian algebra and demonstration loading a
# third-party prior, regulariser or agent plugin builds on; its headers are the SDK's
# include/priorlab/torch/ (installed with the rest of include/priorlab); this folder holds only
# their implementation, so it is not on anyone's include path.
set_target_properties(priorlab_torch_common PROPERTIES EXPORT_NAME torch INTERFACE_INCLUDE_DIRECTORIES "")
target_compile_options(priorlab_torch_common PUBLIC ${TORCH_CXX_FLAGS})
# The fused Adam loop vectorises only with -O3 and without errno on sqrt; FP contraction stays
# off so its results do not depend on whether the compiler found an FMA instruction.
set_source_files_properties(fused_adam.cpp PROPERTIES COMPILE_OPTIONS "-O3;-fno-math-errno;-ffp-contract=off")
# The encoder's ReLU backward is a compare-and-select, which GCC vectorises only when it may
# assume comparisons raise no floating-point exception (nothing here reads the FP flags).
set_source_files_properties(onednn_encoder.cpp byte_patches_avx512.cpp PROPERTIES COMPILE_OPTIONS "-O3;-fno-trapping-math;-ffp-contract=off")
