"""Adversarial frame families (issue 16): every family gives the enumeration optimum, for each
backend and acyclicity encoding, and solver status is reported per frame.

Oracle: the maximum log-likelihood over all BFS-reachable states (`ExactSampler` enumerates
them), compared with the MaxSAT state's log-likelihood within 1e-6 x F nats.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import task

from fss_sat.errors import InputError
from fss_sat.evaluation.adversarial import FAMILIES, family_frames
from fss_sat.samplers import CompiledSampler, ExactSampler, MaxSatSampler, log_likelihood

SMALL = [("blocksworld", "p04", "p03"), ("tables", "p02", "p01"), ("hanoi", "p03", "p04"), ("gripper", "p01", "p02")]
CONFIGS = [("cpsat", "auto"), ("cpsat", "eager"), ("cpsat", "levels"), ("cpsat", "lazy"),
           ("rc2", "auto"), ("rc2", "eager"), ("rc2", "lazy")]  # the solver tier alone


@pytest.mark.oracle
@pytest.mark.parametrize("domain,problem,other", SMALL)
def test_every_family_gives_the_enumeration_optimum(domain, problem, other):
    t, o = task(domain, problem), task(domain, other)
    frames = np.concatenate([family_frames(t, f, 3, seed=5, other=o) for f in FAMILIES])
    assert frames.shape == (3 * len(FAMILIES), t.n_features)
    best = log_likelihood(frames, ExactSampler(t).fit().predict(frames))
    for backend, cycles in CONFIGS:
        s = MaxSatSampler(t, backend=backend, cycles=cycles, timeout=None, portfolio=False).fit()
        X = s.predict(frames)
        assert all(s.satisfies(x) for x in X), (backend, cycles)
        gap = best - log_likelihood(frames, X)
        assert np.all(np.abs(gap) <= 1e-6 * t.n_features), (backend, cycles, gap.max())
        assert not s.result_.timed_out.any() and np.all(s.result_.gap_bound == 0)
        assert not s.result_.by_circuit.any()
    # the default portfolio: fast path, then the circuit for every other frame (these tasks fit)
    s = MaxSatSampler(t).fit()
    X = s.predict(frames)
    assert np.all(np.abs(best - log_likelihood(frames, X)) <= 1e-6 * t.n_features)
    assert np.array_equal(s.result_.by_circuit, ~s.result_.fast_path) and s.result_.by_circuit.any()
    one = np.stack([s.predict(frames[i : i + 1])[0] for i in range(len(frames))])  # frame by frame
    assert np.all(np.abs(best - log_likelihood(frames, one)) <= 1e-6 * t.n_features)
    X = CompiledSampler(t).fit().predict(frames)
    assert np.all(np.abs(best - log_likelihood(frames, X)) <= 1e-6 * t.n_features)


def test_families_are_seeded_and_shaped():
    t, o = task("blocksworld", "p04"), task("blocksworld", "p03")
    for f in FAMILIES:
        a = family_frames(t, f, 4, seed=1, other=o)
        assert a.shape == (4, t.n_features) and np.all((a >= 0) & (a <= 1))
        assert np.array_equal(a, family_frames(t, f, 4, seed=1, other=o))
    assert np.all(family_frames(t, "all-0.01", 2) == 0.01)
    # atoms the other problem does not have are no evidence
    view = family_frames(t, "other-problem", 2, other=o)
    missing = [t.index[n] for n in t.features if n not in o.index]
    assert missing and np.all(view[:, missing] == 0.5)
    with pytest.raises(InputError, match="unknown frame family 'dark'"):
        family_frames(t, "dark", 1)
    with pytest.raises(InputError, match="needs another problem"):
        family_frames(t, "other-problem", 1)
    with pytest.raises(InputError, match="of domain 'tables'"):
        family_frames(t, "other-problem", 1, other=task("tables", "p01"))


def test_levels_need_cpsat_and_unknown_modes_are_refused():
    t = task("blocksworld", "p04")
    with pytest.raises(InputError, match="needs the cpsat backend"):
        MaxSatSampler(t, backend="rc2", cycles="levels").fit()
    with pytest.raises(InputError, match="cycles must be"):
        MaxSatSampler(t, cycles="sometimes").fit()
    assert MaxSatSampler(t).cycle_mode == "auto" and MaxSatSampler(t, backend="rc2", cycles="eager").cycle_mode == "eager"


def test_a_timed_out_frame_reports_a_sound_gap_bound():
    """Lazy bans on an all-zero blocksworld frame with a tiny budget: the state is valid, the
    frame is flagged, and its gap bound is at least its true distance to the optimum."""
    t = task("blocksworld", "p05")
    P = family_frames(t, "all-0", 1)
    best = log_likelihood(P, ExactSampler(t).fit().predict(P))
    s = MaxSatSampler(t, cycles="lazy", timeout=1e-3, portfolio=False).fit()
    X = s.predict(P)
    assert s.satisfies(X[0])
    res = s.result_
    true_gap = float(best[0] - log_likelihood(P, X)[0])
    if res.timed_out[0]:
        assert res.gap_bound[0] >= true_gap - 1e-6 * t.n_features
    else:
        assert res.gap_bound[0] == 0 and abs(true_gap) <= 1e-6 * t.n_features


def test_sample_cli_writes_timed_out_and_gap_bound_columns(tmp_path):
    from fss_sat.cli import main
    from fss_sat.io import read_states, write_probabilities

    t = task("blocksworld", "p04")
    probs = tmp_path / "p.csv"
    write_probabilities(t, family_frames(t, "noisy-2", 3), probs)
    for sampler, gap in (("maxsat", "0"), ("compiled", "0"), ("exact", "0"), ("greedy", "")):
        out = tmp_path / f"{sampler}.csv"
        assert main(["sample", "blocksworld", "p04", "--probs", str(probs), "--sampler", sampler, "-o", str(out)]) == 0
        lines = out.read_text().splitlines()
        assert lines[0].endswith(",timed_out,gap_bound")
        assert [line.rsplit(",", 2)[1:] for line in lines[1:]] == [["0", gap]] * 3
        assert read_states(t, out).shape == (3, t.n_features)  # the status columns read back as metadata


def test_a_repeated_frame_is_answered_from_memory_with_the_same_state():
    t = task("blocksworld", "p05")
    s = MaxSatSampler(t, portfolio=False).fit()
    P = np.concatenate([family_frames(t, "all-0", 1), family_frames(t, "noisy-2", 2, seed=3)])
    first = s.predict(P)
    assert len(s._solved) == int((~s.result_.fast_path).sum())
    again = s.predict(P[::-1])
    assert np.array_equal(again, first[::-1]) and not s.result_.timed_out.any()
    assert np.all(s.result_.gap_bound == 0)
