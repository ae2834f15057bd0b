priorlab_add_test(test_torch_common SOURCES test_torch_common.cpp LIBS priorlab_torch_common)

# Encoder and Adam timings (ctest -L bench; docs/agents.md quotes the line it prints).
priorlab_add_test(test_torch_common_bench SOURCES test_encoder_bench.cpp LIBS priorlab_torch_common LABELS bench)
