// What decides a result's bits on the CPU, and the portable mode that makes them the same on
// every x86-64 CPU with AVX2 and FMA (docs/portability.md).
//
// The last bits of a float computation follow the kernels it was dispatched to: oneDNN picks its
// JIT kernels by the CPU's ISA (the image encoders' matmuls, LibTorch's convolutions), OpenBLAS
// its sgemm kernel by the CPU model (the heads' Linear layers), ATen its vectorised loops by its
// CPU capability. An AVX-512 machine and an AVX2 one therefore disagree in the last digits. The
// kernel class names what each of the three dispatched to; portable mode caps all three to the
// AVX2 (Haswell) kernels, computes on one thread and reads the first layer's patches with the
// scalar loops, so that one manifest gives byte-identical outputs on either class.
#pragma once

#include <string>

#include "core/json_util.h"

namespace priorlab {

// The run's compute settings, from its config (manifest keys kernels, encoder_backend,
// byte_patches; schema defaults native, onednn, vectorised).
struct ComputeSettings {
  std::string kernels = "native";
  std::string encoder_backend = "onednn";
  std::string byte_patches = "vectorised";
  bool portable() const { return kernels == "portable"; }
};
ComputeSettings compute_settings_of(const json& run_config);

// The part of a prior or train stage key the settings contribute: the settings that change bits
// and are not the defaults (so that the keys of runs recorded before these keys existed, all of
// them native on the oneDNN encoder, stay what they were).
json compute_key_fields(const ComputeSettings& s);

// The environment variables through which the settings reach the kernels (read by OpenBLAS when
// it loads, by oneDNN and ATen at their first dispatch, by torch_common at its first encoder).
// Portable: DNNL_MAX_CPU_ISA=AVX2, ATEN_CPU_CAPABILITY=avx2, OPENBLAS_CORETYPE=Haswell,
// PRIORLAB_BYTE_PATCHES=scalar; both modes: PRIORLAB_ENCODER_BACKEND. Native leaves caps a user
// set in place (the kernel class records what they gave).
json compute_environment(const ComputeSettings& s);

// Makes this process's environment what the settings need: sets the variables and returns. Where
// a kernel library is loaded already (OpenBLAS reads its core type when it loads), the program is
// executed again with the same arguments and the new environment, and this does not return.
// Call it before the torch plugins load.
void apply_compute_settings(const ComputeSettings& s);

// main() keeps its arguments here for apply_compute_settings' re-execution.
void set_program_arguments(int argc, char** argv);

// What this process's kernels dispatch to, once the torch plugins are loaded (libdnnl, OpenBLAS):
//   {"onednn": "avx2", "aten": "AVX2", "openblas": "Zen", "class": "avx2.AVX2.Zen",
//    "cpu_flags": ["avx2", "fma", ...]}   (the flags among those that decide a dispatch)
// A library that is not loaded is "none".
json kernel_path();

// The settings as the stage applies them, for provenance's "compute" (portable kernels take the
// scalar byte patches whatever byte_patches says).
json compute_record(const ComputeSettings& s);

// The value of /proc/cpuinfo's first line that starts with `key` ("model name", "flags"), trimmed;
// "" when there is none.
std::string cpuinfo_field(const std::string& key);

// The CPU flags that decide a dispatch, as /proc/cpuinfo lists them (sse4_2 ... avx512_bf16, amx_*).
json dispatch_cpu_flags();

}  // namespace priorlab
