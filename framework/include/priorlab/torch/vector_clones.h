// Hot loops compiled three times, for AVX-512, AVX2 and the baseline x86-64 the distribution
// builds for; the loader picks the widest the CPU has (GCC function multiversioning, resolved
// once per process). The arithmetic is the same in every copy: only the vector width differs,
// and no loop marked with this depends on the order of a floating-point sum across lanes in a
// way the tests could see (each is element-wise, or sums in double).
#pragma once

#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__)
#define PRIORLAB_VECTOR_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#else
#define PRIORLAB_VECTOR_CLONES
#endif
