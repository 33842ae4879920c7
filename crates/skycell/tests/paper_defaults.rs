//! The built-in defaults against the paper's simulation values (Khamidehi &
//! Sousa, arXiv 1906.09550, its simulation section), written down here as
//! literals from the paper and the specification, not from the code's own
//! output: a default that drifts from the paper fails here by name.
//! The fill-ins (values the paper leaves open, docs/model.md says which) are
//! pinned too, in their own test, so that neither kind moves silently.

use skycell::config::{Arrival, Config, Fading, Interference, Method, RateOf};

#[test]
fn the_defaults_are_the_papers_simulation_values() {
    let c = Config::default();
    // Area: 3 km x 3 km, M = 30 (900 cells of 100 m).
    assert_eq!((c.area.x_min, c.area.x_max, c.area.y_min, c.area.y_max), (0.0, 3000.0, 0.0, 3000.0));
    assert_eq!(c.area.grid, 30, "M");
    // N = 8 sub-channels, f_c = 2 GHz.
    assert_eq!(c.channel.subchannels, 8, "N");
    assert_eq!(c.channel.carrier_hz, 2e9, "f_c");
    // H = 100 m, V = 10 m/s.
    assert_eq!(c.abs.altitudes_m, [100.0], "H");
    assert_eq!(c.abs.speed_mps, 10.0, "V");
    // The LoS model's (a, b) = (5, 0.5); the excess losses eta as the linear
    // factors 1 and 20 of eqs. 7-8 (the paper writes them as factors).
    assert_eq!((c.channel.los_a, c.channel.los_b), (5.0, 0.5), "(a, b)");
    assert_eq!((c.channel.eta_los, c.channel.eta_nlos), (1.0, 20.0), "eta");
    assert_eq!(c.channel.fading, Fading::Rayleigh);
    // P_max = 0.2 W per ABS, D_min = 5 m.
    assert_eq!(c.abs.p_max_w, 0.2, "P_max");
    assert_eq!(c.abs.d_min_m, 5.0, "D_min");
    // The reward's betas (10, 0.25, 1000), gamma = 0.9, epsilon = 0.1.
    assert_eq!((c.reward.beta_rate, c.reward.beta_distance, c.reward.beta_collision), (10.0, 0.25, 1000.0));
    assert_eq!(c.learning.gamma, 0.9, "gamma");
    assert_eq!(c.learning.epsilon, 0.1, "epsilon");
    // K = 20 users, J = 2 ABSs; F1 is the ABS's own users' sum-rate.
    assert_eq!(c.users.positions.len(), 20, "K");
    assert_eq!((c.abs.start.len(), c.abs.end.len()), (2, 2), "J");
    assert_eq!(c.reward.rate_of, RateOf::Own, "F1");
    // The paper's allocation is the Lagrange dual; skycell's default is the
    // exact optimum of the same problem (both reach the same sum-rate, a
    // property test), the dual one `method = "dual"`.
    assert_eq!(c.allocation.method, Method::Exact);
}

#[test]
fn the_fill_ins_are_the_documented_ones() {
    let c = Config::default();
    assert_eq!(c.abs.start, vec![[50.0, 50.0], [2950.0, 50.0]]);
    assert_eq!(c.abs.end, vec![[2950.0, 2950.0], [50.0, 2950.0]]);
    assert_eq!(c.flight.steps, 100, "T");
    assert_eq!(c.flight.arrival, Arrival::Deadline);
    assert_eq!(c.channel.noise_dbm, -110.0);
    assert!(c.gbs.enabled);
    assert_eq!((c.gbs.position, c.gbs.height_m, c.gbs.power_w), ([1500.0, 1500.0], 30.0, 0.025));
    assert_eq!(c.learning.alpha, 0.1);
    assert_eq!(c.learning.episodes, 5000);
    assert_eq!(c.learning.q_init, 0.0);
    // skycell's reading of the distributed coupling: the other ABSs' powers
    // of the previous step (docs/model.md 6), not the paper's words.
    assert_eq!(c.allocation.interference, Interference::Previous);
    assert_eq!(c.eval.flights, 100);
    assert_eq!(c.seed, 1);
    // The first and last of the fixed draw of 20 users (docs/model.md 3).
    assert_eq!(c.users.positions[0], [2508.0, 2757.0]);
    assert_eq!(c.users.positions[19], [692.0, 490.0]);
}
