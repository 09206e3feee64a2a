// SRMPC_CLONES: compile a hot function once per x86-64 instruction-set level (baseline,
// v3 = AVX2 + FMA, v4 = AVX-512) and let the loader pick the best the CPU supports (GCC/Clang
// target_clones, an ifunc). `flatten` inlines the callees into each clone so that they are
// vectorised for that level too. The binary stays portable; elsewhere the attribute is just
// `flatten`. Define SRMPC_NO_TARGET_CLONES to build the baseline only. Clang (the fuzz build)
// builds the baseline: it refuses target_clones together with flatten.
#pragma once

#if defined(__x86_64__) && defined(__ELF__) && defined(__GNUC__) && !defined(__clang__) && \
    !defined(SRMPC_NO_TARGET_CLONES)
#define SRMPC_CLONES \
  __attribute__((target_clones("default", "arch=x86-64-v3", "arch=x86-64-v4"), flatten))
#else
#define SRMPC_CLONES __attribute__((flatten))
#endif
