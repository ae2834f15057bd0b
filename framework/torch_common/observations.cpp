#include "priorlab/torch/observations.h"

namespace priorlab::nn {

ObsLayout layout_of(const EnvSpec& spec) {
  ObsLayout layout;
  layout.shape = spec.obs_shape;
  layout.image = spec.obs_dtype == DType::uint8 && spec.obs_shape.size() == 3;
  return layout;
}

torch::Tensor to_network_input(const ObsLayout& layout, const torch::Tensor& raw) {
  // Images stay bytes (a quarter of the floats' size), as (N, C, H, W) in channels-last memory:
  // the HWC bytes copied once, not transposed. The encoders read uint8 as value / 255; the oneDNN
  // one builds its first-layer patches from these bytes directly, the torch one converts them to
  // NCHW floats.
  if (layout.image) return (raw.is_contiguous() ? raw.clone() : raw.contiguous()).permute({0, 3, 1, 2});
  return raw.to(torch::kFloat32).reshape({raw.size(0), layout.features()});
}

torch::Tensor observations_to_tensor(const ObsLayout& layout, const void* data, std::int64_t n) {
  std::vector<std::int64_t> shape{n};
  shape.insert(shape.end(), layout.shape.begin(), layout.shape.end());
  auto dtype = layout.image ? torch::kUInt8 : torch::kFloat32;
  // from_blob does not copy; to_network_input makes the one copy.
  auto raw = torch::from_blob(const_cast<void*>(data), shape, torch::TensorOptions().dtype(dtype));
  return to_network_input(layout, raw);
}

}  // namespace priorlab::nn
