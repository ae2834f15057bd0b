#include "observations.h"

namespace priorlab::nn {

ObsLayout layout_of(const EnvSpec& spec) {
  ObsLayout layout;
  layout.shape = spec.obs_shape;
  layout.image = spec.obs_dtype == DType::uint8 && spec.obs_shape.size() == 3;
  return layout;
}

torch::Tensor to_network_input(const ObsLayout& layout, const torch::Tensor& raw) {
  // Convert while the bytes are still NHWC (one contiguous pass), then view as NCHW: the result
  // is channels-last, which the encoders read without another copy (even at batch 1, where a
  // strided conversion came out NCHW and was copied back).
  if (layout.image) return raw.to(torch::kFloat32).div_(255.0).permute({0, 3, 1, 2});
  return raw.to(torch::kFloat32).reshape({raw.size(0), layout.features()});
}

torch::Tensor observations_to_tensor(const ObsLayout& layout, const void* data, std::int64_t n) {
  std::vector<std::int64_t> shape{n};
  shape.insert(shape.end(), layout.shape.begin(), layout.shape.end());
  auto dtype = layout.image ? torch::kUInt8 : torch::kFloat32;
  // from_blob does not copy; to_network_input makes the one float copy.
  auto raw = torch::from_blob(const_cast<void*>(data), shape, torch::TensorOptions().dtype(dtype));
  return to_network_input(layout, raw);
}

}  // namespace priorlab::nn
