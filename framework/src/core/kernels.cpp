#include "core/kernels.h"

#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>
#include <vector>

#include <dlfcn.h>
#include <link.h>
#include <unistd.h>

namespace priorlab {

namespace {

std::vector<std::string>& program_arguments() {
  static std::vector<std::string> args;
  return args;
}

// Set by apply_compute_settings before it executes the program again: a second pass that still
// finds the environment wrong stops instead of looping.
constexpr const char* kReexecGuard = "PRIORLAB_COMPUTE_REEXEC";

std::string env_or(const char* name, const std::string& otherwise) {
  const char* v = std::getenv(name);
  return v && *v ? std::string(v) : otherwise;
}

std::set<std::string> cpu_flags() {
  std::istringstream words(cpuinfo_field("flags"));
  std::set<std::string> flags;
  std::string w;
  while (words >> w) flags.insert(w);
  return flags;
}

json deciding_flags(const std::set<std::string>& flags) {
  // The flags the three libraries' dispatchers test (oneDNN's ISA levels, OpenBLAS's core
  // detection, ATen's capability, the byte-patch kernels).
  static const char* deciding[] = {"sse4_1",   "sse4_2",      "avx",         "f16c",        "fma",
                                   "avx2",     "avx512f",     "avx512dq",    "avx512cd",    "avx512bw",
                                   "avx512vl", "avx512_vnni", "avx512_bf16", "avx512_fp16", "avx_vnni",
                                   "amx_tile", "amx_bf16",    "amx_int8"};
  json out = json::array();
  for (const char* f : deciding)
    if (flags.count(f)) out.push_back(f);
  return out;
}

// The paths of the shared objects this process has loaded.
std::vector<std::string> loaded_objects() {
  std::vector<std::string> out;
  dl_iterate_phdr(
      [](struct dl_phdr_info* info, size_t, void* data) {
        if (info->dlpi_name && *info->dlpi_name)
          static_cast<std::vector<std::string>*>(data)->push_back(info->dlpi_name);
        return 0;
      },
      &out);
  return out;
}

// A symbol of an already loaded library whose file name contains `part`; null when none is.
void* loaded_symbol(const std::vector<std::string>& objects, const std::string& part, const char* symbol) {
  for (const auto& path : objects) {
    auto slash = path.rfind('/');
    std::string file = slash == std::string::npos ? path : path.substr(slash + 1);
    if (file.find(part) == std::string::npos) continue;
    void* handle = ::dlopen(path.c_str(), RTLD_LAZY | RTLD_NOLOAD);
    if (!handle) continue;
    void* s = ::dlsym(handle, symbol);
    ::dlclose(handle);
    if (s) return s;
  }
  return nullptr;
}

std::string onednn_isa_name(int isa) {
  // dnnl_cpu_isa_t of oneDNN 2.x (dnnl_types.h).
  switch (isa) {
    case 0x0:
      return "all";
    case 0x1:
      return "sse41";
    case 0x3:
      return "avx";
    case 0x7:
      return "avx2";
    case 0xf:
      return "avx512_mic";
    case 0x1f:
      return "avx512_mic_4ops";
    case 0x27:
      return "avx512_core";
    case 0x67:
      return "avx512_core_vnni";
    case 0xe7:
      return "avx512_core_bf16";
    case 0x3e7:
      return "avx512_core_amx";
    case 0x407:
      return "avx2_vnni";
  }
  return "isa_" + std::to_string(isa);
}

}  // namespace

std::string cpuinfo_field(const std::string& key) {
  std::ifstream in("/proc/cpuinfo");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind(key, 0) != 0) continue;
    const auto colon = line.find(':');
    if (colon == std::string::npos) continue;
    std::string value = line.substr(colon + 1);
    value.erase(0, value.find_first_not_of(" \t"));
    while (!value.empty() && (value.back() == ' ' || value.back() == '\r')) value.pop_back();
    return value;
  }
  return "";
}

ComputeSettings compute_settings_of(const json& run_config) {
  ComputeSettings s;
  if (!run_config.is_object()) return s;
  s.kernels = run_config.value("kernels", s.kernels);
  s.encoder_backend = run_config.value("encoder_backend", s.encoder_backend);
  s.byte_patches = run_config.value("byte_patches", s.byte_patches);
  return s;
}

json compute_key_fields(const ComputeSettings& s) {
  json out = json::object();
  if (s.kernels != "native") out["kernels"] = s.kernels;
  if (s.encoder_backend != "onednn") out["encoder_backend"] = s.encoder_backend;
  // byte_patches: the same bits either way (OnednnEncoder's byte-patch test), so not a key.
  return out;
}

json compute_environment(const ComputeSettings& s) {
  json env = {{"PRIORLAB_ENCODER_BACKEND", s.encoder_backend}};
  if (s.portable()) {
    env["DNNL_MAX_CPU_ISA"] = "AVX2";
    env["ATEN_CPU_CAPABILITY"] = "avx2";
    env["OPENBLAS_CORETYPE"] = "Haswell";
    env["PRIORLAB_BYTE_PATCHES"] = "scalar";
  } else {
    env["PRIORLAB_BYTE_PATCHES"] = s.byte_patches;
  }
  return env;
}

void set_program_arguments(int argc, char** argv) {
  auto& args = program_arguments();
  args.assign(argv, argv + argc);
}

void apply_compute_settings(const ComputeSettings& s) {
  const json env = compute_environment(s);
  // OpenBLAS reads its core type when it loads, oneDNN and ATen theirs at their first dispatch:
  // the host loads them with the torch plugins, so setting the variables first is enough; where
  // one of them is loaded already, a different value needs a new process.
  bool loaded = false;
  for (const auto& o : loaded_objects())
    for (const char* part : {"libopenblas", "libblas.so", "libdnnl", "libtorch_cpu"})
      loaded = loaded || o.find(part) != std::string::npos;
  bool reexec = false;
  for (auto it = env.begin(); it != env.end(); ++it) {
    const std::string want = it.value().get<std::string>();
    if (env_or(it.key().c_str(), "") == want) continue;
    if (loaded && it.key() != "PRIORLAB_ENCODER_BACKEND" && it.key() != "PRIORLAB_BYTE_PATCHES")
      reexec = true;
    ::setenv(it.key().c_str(), want.c_str(), 1);
  }
  if (!reexec) {
    ::unsetenv(kReexecGuard);
    return;
  }
  if (std::getenv(kReexecGuard))
    throw UserError("kernels " + s.kernels +
                    ": the kernel libraries were loaded before their variables could be set, "
                    "even after executing priorlab again");
  const auto& args = program_arguments();
  if (args.empty())
    throw UserError("kernels " + s.kernels +
                    ": the kernel libraries are loaded already and the program's arguments unknown");
  ::setenv(kReexecGuard, "1", 1);
  std::vector<char*> argv;
  for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  std::fflush(stdout);
  std::fflush(stderr);
  ::execv("/proc/self/exe", argv.data());
  throw UserError("kernels " + s.kernels + ": cannot execute priorlab again: " + std::strerror(errno));
}

json dispatch_cpu_flags() { return deciding_flags(cpu_flags()); }

json compute_record(const ComputeSettings& s) {
  const json env = compute_environment(s);
  return {{"kernels", s.kernels},
          {"encoder_backend", env["PRIORLAB_ENCODER_BACKEND"]},
          {"byte_patches", env["PRIORLAB_BYTE_PATCHES"]}};
}

json kernel_path() {
  const auto objects = loaded_objects();
  const auto flags = cpu_flags();
  json out;
  std::string onednn = "none";
  if (void* f = loaded_symbol(objects, "libdnnl", "dnnl_get_effective_cpu_isa"))
    onednn = onednn_isa_name(reinterpret_cast<int (*)()>(f)());
  // LibTorch 1.13 keeps AVX-512 opt-in (ATEN_CPU_CAPABILITY=avx512): its choice is the variable,
  // else AVX2 where the CPU has AVX2 and FMA (its get_cpu_capability is not exported).
  std::string aten = "none";
  bool torch = false;
  for (const auto& o : objects) torch = torch || o.find("libtorch_cpu") != std::string::npos;
  if (torch) {
    std::string cap = env_or("ATEN_CPU_CAPABILITY", "");
    for (auto& c : cap) c = static_cast<char>(std::toupper(static_cast<unsigned char>(c)));
    aten = !cap.empty() ? cap : (flags.count("avx2") && flags.count("fma") ? "AVX2" : "DEFAULT");
  }
  std::set<std::string> cores;
  for (const char* part : {"libblas.so", "libopenblas"}) {
    if (void* f = loaded_symbol(objects, part, "openblas_get_corename")) {
      const char* name = reinterpret_cast<char* (*)()>(f)();
      if (name) cores.insert(name);
    }
  }
  std::string openblas;
  for (const auto& c : cores) openblas += (openblas.empty() ? "" : "+") + c;
  if (openblas.empty()) openblas = "none";
  out["onednn"] = onednn;
  out["aten"] = aten;
  out["openblas"] = openblas;
  out["class"] = onednn + "." + aten + "." + openblas;
  out["cpu_flags"] = deciding_flags(flags);
  return out;
}

}  // namespace priorlab
