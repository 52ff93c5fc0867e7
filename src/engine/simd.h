/* Loops over grains or contacts that the compiler makes in vector registers: one copy of such a
 * function for each instruction set the machine may have (SSE2, which every x86-64 has, AVX2
 * twice as wide, AVX-512 four times with 32 registers), the one for the machine chosen when
 * the program starts. All copies
 * give the same bits: vector additions, multiplications, divisions and square roots round as
 * the scalar ones do, and no multiply-add is fused (-ffp-contract=off). Elsewhere, and under the
 * sanitizers (or built with -DCRATER_SIMD_ONE_COPY, to check that the copies agree), one copy. */
#ifndef CRATER_SIMD_H
#define CRATER_SIMD_H

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__SANITIZE_ADDRESS__) && \
    !defined(CRATER_SIMD_ONE_COPY)
#define CRATER_SIMD_CLONES __attribute__((target_clones("arch=x86-64-v4", "avx2", "default")))
#else
#define CRATER_SIMD_CLONES
#endif

#endif
