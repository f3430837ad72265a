"""The plan check (rpoplan.plans): memoised superposition equals propagate, sparse plans equal dense ones.

``make_plan`` verifies every plan by propagating its burns with the CW
transition matrices (Dannemiller eq. 1), memoised per epoch so that a
re-solve reuses them.  These tests hold it to ``rpoplan.propagate`` (the
unmemoised eq. 1) and to the assembled ``A s0 + B dv``.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import rpoplan
from rpoplan import assemble, load_scenario, propagate, solve_exact
from rpoplan.plans import make_plan
from rpoplan.dynamics import _propagate
from rpoplan.dynamics._propagate import constraint_states as _constraint_states

from conftest import PROBLEMS


@pytest.fixture(scope="module")
def numex():
    return load_scenario(PROBLEMS / "dannemiller-numerical-example.toml")


def _assert_same_states(got, ref, sc):
    """States computed two ways agree to rounding: 1e-12 relative, or 1e-13 of the scenario's length scale L
    (positions) and of L ω (velocities) for entries near zero."""
    from rpoplan.assembly import length_scale

    atol = 1e-13 * length_scale(sc) * np.array([1, 1, 1, sc.omega, sc.omega, sc.omega])
    err = np.abs(got - ref) - 1e-12 * np.abs(ref) - atol
    assert np.all(err <= 0), (got - ref)[np.unravel_index(np.argmax(err), err.shape)]


def _propagated(sc, vecs):
    return propagate(sc.omega, sc.t0, sc.s0, [c.time for c in sc.constraints], [b.time for b in sc.burns], list(vecs))


@settings(max_examples=60, deadline=None)
@given(
    s0=st.lists(st.floats(-1e5, 1e5), min_size=6, max_size=6),
    dv=st.lists(st.floats(-50.0, 50.0), min_size=10, max_size=10),
    zero=st.lists(st.booleans(), min_size=5, max_size=5),
)
def test_memoised_superposition_equals_propagate(numex, s0, dv, zero):
    sc = numex.with_initial_state(s0)
    sy = assemble(sc)
    d = np.array(dv)
    vecs = sy.dv_vectors(d)
    vecs[np.array(zero)] = 0.0  # burns that do not fire are skipped: the values must not change
    got = _constraint_states(sc, vecs)
    want = _propagated(sc, vecs)
    scale = np.abs(want).max() + 1.0
    assert np.abs(got - want).max() <= 1e-12 * scale
    # And the same twice over (the second call is served from the memo).
    assert np.array_equal(_constraint_states(sc, vecs), got)


def test_memo_follows_a_new_epoch_and_mean_motion(numex):
    plan = solve_exact(numex)
    vecs = np.array([b.dv for b in plan.burns])
    first = _constraint_states(numex, vecs)
    later = dataclasses.replace(numex, t0=numex.t0 - 100.0)
    other_w = dataclasses.replace(numex, target=dataclasses.replace(numex.target, omega=numex.omega * 1.01))
    for sc in (later, other_w):
        got = _constraint_states(sc, vecs)
        assert not np.allclose(got, first)
        _assert_same_states(got, _propagated(sc, vecs), sc)


def test_constraint_values_equal_the_assembled_system(numex):
    plan = solve_exact(numex)
    sy = plan.system
    achieved_linear = sy.A @ numex.s0 + sy.B @ plan.components  # rows · s at each epoch (elevation row: 0)
    for c, v, row_label in zip(plan.constraints, achieved_linear, sy.row_labels):
        assert c.label == row_label
        if c.label.startswith("elevation"):
            assert c.residual == pytest.approx(0.0, abs=1e-10)
        else:
            assert c.achieved == pytest.approx(v, rel=1e-10, abs=1e-9)


def test_sparse_plan_equals_the_dense_plan(numex):
    plan = solve_exact(numex)
    sy = plan.system
    dv = np.array(plan.components)
    off = [1, 3]  # NH and TPI set to zero: a plan that fires NC, NSR and TPF only
    for k in off:
        dv[sy.col_burn == k] = 0.0
    dense = make_plan(sy, dv, "exact")
    z = np.zeros(3)
    z.setflags(write=False)
    zero = [rpoplan.BurnResult(name=b.name, time=b.time, dv=z, magnitude=0.0) for b in numex.burns]
    sparse = make_plan(sy, dv, "exact", zero_burns=zero)
    assert [b.name for b in sparse.burns] == [b.name for b in dense.burns]
    for a, b in zip(sparse.burns, dense.burns):
        assert np.array_equal(a.dv, b.dv) and a.magnitude == b.magnitude
    for a, b in zip(sparse.constraints, dense.constraints):
        assert a.label == b.label and a.achieved == pytest.approx(b.achieved, rel=1e-13, abs=1e-12)
    assert sparse.burns[1] is zero[1] and sparse.burns[0] is not zero[0]  # the zero burns are shared
    assert sparse.burns[0].dv.flags.writeable is False and sparse.components.flags.writeable is False
    assert rpoplan.Plan is type(sparse)


def test_times_before_the_epoch_are_an_error_as_in_propagate(numex):
    # Scenario construction rejects them; a hand-made replace of t0 must not slip through the memo.
    late = dataclasses.replace(numex, t0=numex.constraints[0].time + 1.0)
    vecs = np.zeros((len(numex.burns), 3))
    with pytest.raises(rpoplan.ScenarioError, match="t0"):
        _constraint_states(late, vecs)
    with pytest.raises(rpoplan.ScenarioError):
        _propagated(late, vecs)


def test_constraint_rows_are_read_only(numex):
    c = numex.constraints[0]
    with pytest.raises(ValueError):
        c.row[0] = 2.0
    # A constraint made by hand with a writable row gets a read-only copy.
    row = np.array([1.0, 0, 0, 0, 0, 0])
    made = dataclasses.replace(c, row=row)
    row[0] = 5.0
    assert made.row[0] == 1.0 and not made.row.flags.writeable


def test_many_firing_burns_go_through_propagate_unmemoised():
    # A full solve on a grid has every burn ~nonzero: checked by propagate, not memoised.
    from rpoplan.convex import expand_grid

    sc = expand_grid(load_scenario(PROBLEMS / "dannemiller-grid.toml"))
    sy = assemble(sc)
    vecs = sy.dv_vectors(np.random.default_rng(2).normal(size=sy.shape[1]) * 1e-3)
    assert (np.any(vecs != 0, axis=1)).sum() > _propagate.MEMO_BURNS
    _propagate._epochs_of.cache_clear()  # the memo is shared by value with earlier tests of the same scenario
    got = _constraint_states(sc, vecs)
    _assert_same_states(got, _propagated(sc, vecs), sc)
    assert not _propagate._epochs(sc.constraints, sc.burns, sc.model, sc.t0)["blocks"]


def test_plan_states_are_the_propagated_constraint_states(numex):
    # The states the plan check reads are the plan's own, equal to an independent propagation through
    # the burns (rpoplan.propagate) and read-only.
    plan = solve_exact(numex)
    ref = propagate(numex.omega, numex.t0, numex.s0, [c.time for c in numex.constraints], plan.times, plan.dv)
    _assert_same_states(plan.constraint_states, ref, numex)
    assert not plan.constraint_states.flags.writeable


def test_e_i_separation_is_formed_when_read_and_travels_by_value(numex):
    import pickle

    from rpoplan.plans._info import Deferred
    from rpoplan.safety import ei_separation

    plan = solve_exact(numex)
    assert isinstance(plan.info.__dict__["_ei_separation"], Deferred)  # not paid for by a solve
    got = plan.info.ei_separation
    assert [e.to_dict() for e in got] == [e.to_dict() for e in ei_separation(plan)]
    assert plan.info.ei_separation is got  # formed once
    fresh = solve_exact(numex)
    sent = pickle.loads(pickle.dumps(fresh.info))  # resolved before pickling (a Deferred holds a function)
    assert [e.to_dict() for e in sent.ei_separation] == [e.to_dict() for e in got]
    assert "ei_separation" in plan.to_dict()


@given(st.lists(st.sampled_from([0.0, -0.0, 1.0, 2.5, -3.0, 1e300, 5e-324]) | st.floats(allow_nan=False),
                max_size=40))
@settings(max_examples=200, deadline=None)
def test_sorted_unique_is_np_unique(values):
    from rpoplan._arrays import sorted_unique

    got, ref = sorted_unique(values), np.unique(np.asarray(values, dtype=float))
    assert got.shape == ref.shape and np.array_equal(got, ref)


def test_result_objects_are_formed_on_first_read_from_the_checked_states(numex):
    # make_plan checks the states and forms the BurnResult / ConstraintResult objects when first read:
    # they must be those of an independent propagation, and a pickle must carry values, not callables.
    import pickle

    from rpoplan.plans._info import Deferred

    sy = assemble(numex)
    dv = solve_exact(numex).components
    plan = make_plan(sy, dv, "exact")
    assert isinstance(plan.__dict__["_constraints"], Deferred) and isinstance(plan.__dict__["_burns"], Deferred)
    ref = _propagated(numex, plan.dv)  # dv reads the burns: formed now
    assert not isinstance(plan.__dict__["_burns"], Deferred)
    _assert_same_states(plan.constraint_states, ref, numex)
    for c, r, s in zip(numex.constraints, plan.constraints, plan.constraint_states):
        assert r.label == c.label and r.target == c.target
        assert r.achieved == pytest.approx(float(c.achieved(s)), rel=1e-13, abs=1e-300)
    fresh = make_plan(sy, dv, "exact")
    state = pickle.loads(pickle.dumps(fresh)).__dict__
    assert not any(isinstance(v, Deferred) for v in state.values())
    assert [r.achieved for r in state["_constraints"]] == [r.achieved for r in plan.constraints]
    assert [b.magnitude for b in state["_burns"]] == [b.magnitude for b in plan.burns]
    with pytest.raises(TypeError, match="burns and constraints"):
        rpoplan.Plan(scenario=numex, system=plan.system, method="exact", components=plan.components)


def test_check_states_finds_every_non_finite_number_and_only_those(numex):
    from rpoplan.plans import check_states

    dv = np.ones(10)
    states = np.ones((len(numex.constraints), 6))
    states[:, 0] = 5e4  # no elevation constraint at zero range
    check_states(numex, dv, states)
    for bad in (np.nan, np.inf, -np.inf):
        d = dv.copy()
        d[3] = bad
        with pytest.raises(rpoplan.PlanCheckError, match="non-finite burn components"):
            check_states(numex, d, states)
        s = states.copy()
        s[2, 4] = bad
        with pytest.raises(rpoplan.PlanCheckError, match="not finite at the constraint epochs"):
            check_states(numex, dv, s)
    # Opposite infinities and huge finite values (a sum of them would overflow) are told apart.
    s = states.copy()
    s[0, 1], s[1, 1] = np.inf, -np.inf
    with pytest.raises(rpoplan.PlanCheckError, match="not finite"):
        check_states(numex, dv, s)
    check_states(numex, np.full(10, 1e308), np.full_like(states, 1e308))
