"""skycell.evaluate: any policy through the PettingZoo environment, scored
by compare's evaluator; equal to compare's row of the same flights and to
`skycell score` on the same moves."""

import json
import subprocess

import pytest
import skycell
from test_envs import SMALL, direct_action

FLIGHTS = 6


def direct_policy(m):
    return lambda obs: {a: direct_action(o, m) for a, o in obs.items()}


def test_a_policy_scored_equals_compare_s_row_of_the_same_flights():
    ev = skycell.evaluate(direct_policy(6), flights=FLIGHTS, name="mine", samples=4, **SMALL)
    cmp = skycell.compare(methods=["direct", "optimum"], samples=4, eval_flights=FLIGHTS, **SMALL)
    direct = next(r for r in cmp["methods"] if r["name"] == "direct")
    assert ev.avg_sum_rate == direct["avg_sum_rate"]["mean"]
    assert ev.avg_sum_rate_ci95 == direct["avg_sum_rate"]["ci95"]
    assert ev.gap_pct == direct["gap_to_optimum_pct"]
    assert (ev.reference, ev.flights, ev.name, ev.arrival_rate) == ("optimum", FLIGHTS, "mine", 1.0)
    assert ev.gap_ci95_pct is not None and ev.gap_ci95_pct >= 0.0


def test_it_equals_skycell_score_on_the_same_moves(skycell_bin, tmp_path):
    ev = skycell.evaluate(direct_policy(6), flights=FLIGHTS, name="mine", samples=4, **SMALL)
    moves = tmp_path / "moves.csv"
    moves.write_text(ev.actions_csv)
    sets = [f"{k.split('_', 1)[0]}.{k.split('_', 1)[1]}={v}" for k, v in SMALL.items()] + [f"eval.flights={FLIGHTS}"]
    out = tmp_path / "scored"
    subprocess.run([skycell_bin, "score", "--quiet", "--samples", "4", "--actions", str(moves), "--name", "mine",
                    *[a for s in sets for a in ("--set", s)], "--out", str(out)], check=True)
    cli = json.loads((out / "compare.json").read_text())
    assert cli["methods"][0] == ev.comparison["methods"][0]
    assert cli["optimum"]["expected_avg_sum_rate"] == ev.comparison["optimum"]["expected_avg_sum_rate"]


def test_a_bad_policy_is_refused_with_its_flight_and_step():
    with pytest.raises(TypeError, match="flight 0, step 0: the policy returned list"):
        skycell.evaluate(lambda obs: [0, 0], flights=1, reference=False, **SMALL)
    # -x from the south-west corner is not in the mask.
    with pytest.raises(ValueError, match="flight 0, step 0: .*not allowed"):
        skycell.evaluate(lambda obs: {a: 1 for a in obs}, flights=1, reference=False, **SMALL)
    with pytest.raises(ValueError, match="flights is 0"):
        skycell.evaluate(direct_policy(6), flights=0, **SMALL)


def test_positions_off_the_grid_score_as_compare_s_sca_row_and_bad_ones_are_refused():
    cmp = skycell.compare(methods=["optimum", "sca"], samples=4, eval_flights=FLIGHTS, eval_sca_iterations=10, **SMALL)
    rows = {r["name"]: r for r in cmp["methods"]}
    # sca flies one flight on every evaluation flight: flight 0's points.
    sca = rows["sca"]
    flight = [[[x, y, 100.0] for x, y in path] for path in sca["trajectories"]]
    ev = skycell.evaluate_positions([flight] * FLIGHTS, name="mine", samples=4, eval_flights=FLIGHTS, **SMALL)
    assert ev.avg_sum_rate == sca["avg_sum_rate"]["mean"]
    assert ev.energy_kj == sca["energy_kj"]["mean"]
    assert (ev.reference, ev.collisions, ev.arrival_rate) == ("optimum", 0, 1.0)
    assert ev.positions_csv.startswith("flight,step,abs,x_m,y_m,h_m\n0,0,0,")
    # The grid optimum's centres fly as its moves.
    opt = [[[x, y, 100.0] for x, y in path] for path in rows["optimum"]["trajectories"]]
    ev = skycell.evaluate_positions([opt] * FLIGHTS, samples=4, eval_flights=FLIGHTS, **SMALL)
    assert ev.avg_sum_rate == rows["optimum"]["avg_sum_rate"]["mean"] and ev.gap_pct == 0.0
    fast = [[list(p) for p in path] for path in flight]
    fast[0][1][0] += 600.0
    with pytest.raises(ValueError, match="flight 0, step 1, ABS 0: .*faster than the speed limit"):
        skycell.evaluate_positions([fast] * FLIGHTS, eval_flights=FLIGHTS, reference=False, **SMALL)
