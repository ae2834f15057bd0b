// What the encoder (onednn_encoder.cpp) and the bench's matmul census (matmul_census.cpp) share of
// oneDNN: one CPU engine for the process, one stream per thread, and the fused ReLU post-op.
#pragma once

#include <oneapi/dnnl/dnnl.hpp>

namespace priorlab::nn {

dnnl::engine& cpu_engine();
dnnl::stream& cpu_stream();  // this thread's
dnnl::primitive_attr relu_attr();

}  // namespace priorlab::nn
