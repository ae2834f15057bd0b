# torch_common: the paper's networks and Gaussian algebra, shared by the prior and agent plugins.
# A static library (hidden visibility) linked into each torch plugin; only those include torch.
priorlab_add_plugin_core(priorlab_torch_common
  SOURCES networks.cpp gaussian.cpp observations.cpp threads.cpp
  LIBS ${TORCH_LIBRARIES} ${CMAKE_DL_LIBS})
target_compile_options(priorlab_torch_common PUBLIC ${TORCH_CXX_FLAGS})
