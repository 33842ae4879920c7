//! Any bytes as `skycell alloc` input: errors or a finite, feasible
//! allocation, never a panic.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(inst) = serde_json::from_slice::<skycell::allocation::Instance>(data) {
        if let Ok(sol) = inst.solve() {
            assert!(sol.sum_rate.is_finite() && sol.sum_rate >= 0.0, "rate {}", sol.sum_rate);
            let total: f64 = sol.power_w.iter().sum();
            assert!(total <= inst.p_max_w * (1.0 + 1e-9), "power {total} > {}", inst.p_max_w);
            assert!(sol.power_w.iter().all(|p| p.is_finite() && *p >= 0.0));
        }
    }
});
