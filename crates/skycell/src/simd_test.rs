//! What a test of a vector kernel does on a CPU without the kernel's
//! instructions: it says so on stderr (past the test harness's capture, so
//! the skip is seen), and it fails where `SKYCELL_REQUIRE_SIMD` (a comma
//! list of `avx2`, `avx512`) names them: `scripts/test` sets it from the
//! CPU's flags, so a CI machine that has a feature never skips its tests.

use std::io::Write;

/// Whether the CPU has `feature` (`"avx2"`, or `"avx512"`: AVX-512F and
/// VL with AVX2, what the kernels need); a test returns early on `false`.
pub(crate) fn present(feature: &str) -> bool {
    let has = detect(feature);
    if !has {
        let required = std::env::var("SKYCELL_REQUIRE_SIMD").unwrap_or_default();
        assert!(
            !required.split(',').any(|f| f.trim() == feature),
            "SKYCELL_REQUIRE_SIMD={required} requires {feature}, but this CPU lacks it: the {feature} kernels would go untested"
        );
        let _ = writeln!(std::io::stderr(), "skipped: this CPU lacks {feature}; its kernels were not tested here");
    }
    has
}

fn detect(feature: &str) -> bool {
    match feature {
        "avx2" => crate::cpu::has_avx2(),
        "avx512" => crate::cpu::has_avx512(),
        other => panic!("unknown SIMD feature {other}"),
    }
}

#[test]
fn a_required_feature_is_present() {
    // Under scripts/test every feature of this CPU is required: none skips.
    let required = std::env::var("SKYCELL_REQUIRE_SIMD").unwrap_or_default();
    for f in required.split(',').map(str::trim).filter(|f| !f.is_empty()) {
        assert!(present(f), "{f}");
    }
}
