//! What the CPU offers the vector kernels, detected at run time, in one
//! place: every kernel that has an AVX2 or AVX-512 path (the step's
//! allocation kernels, the fading sampler, the logarithm) and the SIMD tests
//! ask here.

/// Whether the CPU has AVX2.
pub fn has_avx2() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Whether the CPU has AVX-512F, AVX-512VL and AVX2 (what every AVX-512
/// kernel here is compiled for, at most).
pub fn has_avx512() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx512f")
            && std::arch::is_x86_feature_detected!("avx512vl")
            && std::arch::is_x86_feature_detected!("avx2")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}
