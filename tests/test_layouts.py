"""Layouts for any domain: every role is drawn and read back from the pixels, spec files and
their errors, every shipped domain's built-in layout, determinism per seed, and an IPC gripper
problem nobody here wrote, rendered from a JSON spec through the CLI.

Oracles: the states the images were rendered from (BFS-reachable states of the task).
"""

from __future__ import annotations

import json
import re

import numpy as np
import pytest
from conftest import ROOT, assert_renders_per_seed, run_cli, task

from fss_sat import StateSpace, load_task
from fss_sat.errors import InputError
from fss_sat.io import write_states
from fss_sat.scenes import CAMERA, ImageEstimator, layout_for, layout_from_spec, read_spec, render_state, render_states
from fss_sat.scenes.layout import BUILTIN, GRIPPER, TABLE
from fss_sat.scenes.scene import FLOOR, WALL, scene_boxes

IPC = ROOT / "tests" / "data" / "ipc_dev" / "gripper"
IPC_SPEC = {"agent": "at-robby", "place": "at", "held": "carry", "empty": "free"}
#: one small problem per shipped domain (the domains/ folder holds these six)
SHIPPED = [("blocksworld", "p04"), ("tables", "p02"), ("realrobot", "p01"), ("hanoi", "p04"), ("gripper", "p02"),
           ("containers", "p04")]


def sample(t, n=60, seed=0):
    """Up to `n` BFS-reachable states of `t`, in state-index order."""
    B = StateSpace.build(t).bit_matrix()
    idx = np.sort(np.random.default_rng(seed).choice(len(B), min(n, len(B)), replace=False))
    return B[idx]


def ipc_gripper():
    return load_task(str(IPC / "domain.pddl"), str(IPC / "prob01.pddl"))


def read_right(t, layout, states, images):
    """Share of atoms read right (threshold 0.5), overall and per predicate."""
    P = ImageEstimator(t, layout).estimate_probabilities(images)
    ok = (P > 0.5) == states
    preds = [f.split("(")[0] for f in t.features]
    per = {p: float(ok[:, [k for k, q in enumerate(preds) if q == p]].mean()) for p in sorted(set(preds))}
    return float(ok.mean()), per


def test_the_shipped_domains_are_the_built_in_ones_and_the_docs_show_them():
    assert {d for d, _ in SHIPPED} == {p.name for p in (ROOT / "domains").iterdir() if (p / "domain.pddl").is_file()}
    assert set(BUILTIN) == {d for d, _ in SHIPPED}
    rows = re.findall(r"^\| (\w+) \| `(\{.*\})` \|$", (ROOT / "docs" / "vision.md").read_text(), re.M)
    assert {d: json.loads(spec) for d, spec in rows} == BUILTIN


@pytest.mark.parametrize("domain,problem", SHIPPED)
@pytest.mark.parametrize("instruct", [True, False])
def test_every_shipped_domain_reads_back_from_clean_renderings(domain, problem, instruct):
    t = task(domain, problem)
    L = layout_for(t)
    S = sample(t)
    acc, per = read_right(t, L, S, render_states(t, L, S, instruct=instruct, seed=2))
    assert acc >= 0.99, per
    # each predicate, not just the many atoms that never hold; the vision variant's held items hang
    # 2-4 rows above a support (blocksworld's clear, gripper's free: 96-98% at worst)
    assert min(per.values()) >= (1.0 if instruct else 0.95), per


@pytest.mark.parametrize("domain", ["hanoi", "gripper", "containers"])
def test_new_layouts_are_byte_identical_per_seed(domain):
    t = task(domain, "p03")
    L = layout_for(t)
    S = sample(t, 12)
    for instruct in (True, False):
        assert_renders_per_seed(t, L, S, CAMERA, instruct, 5)
    assert layout_for(t) == L  # the layout itself is a function of the task


def _boxes(t, L, state, instruct=True, seed=0):
    """name -> its box (y0, y1, x0, x1) for one state: objects by their colour, the robot's steel
    as "steel" (its first, top box), the ground as "ground"."""
    by_colour = {L.colour(n): n for n in (*L.regions, *L.items, *L.hands)}
    out: dict[str, tuple] = {}
    for b in scene_boxes(t, L, state, np.random.default_rng(seed), instruct=instruct):
        name = by_colour.get(tuple(b[4])) or {GRIPPER: "steel", TABLE: "ground"}.get(tuple(b[4]))
        out.setdefault(name, tuple(b[:4]))
    return out


def _state(t, atoms):
    bits = np.zeros(t.n_features, bool)
    bits[[t.index[a] for a in atoms]] = True
    return bits


def test_agent_and_named_grippers_are_drawn_where_the_atoms_say():
    t = task("gripper", "p01")
    L = layout_for(t)
    assert L.regions == ("rooma", "roomb") and L.items == ("ball1", "ball2") and L.hands == ("left", "right")
    s = _state(t, ["at-robby(roomb)", "carry(ball1,right)", "free(left)", "at(ball2,rooma)"])
    for instruct in (True, False):
        b = _boxes(t, L, s, instruct)
        assert b["roomb"][2] <= b["steel"][2] and b["steel"][3] <= b["roomb"][3]  # the robot over its room
        assert b["steel"][1] == b["left"][0] == b["right"][0]  # hands hang from the body
        assert b["left"][3] <= b["right"][2]  # left of right, as the objects are listed
        assert b["ball1"][0] == b["right"][1] and b["right"][2] <= b["ball1"][2] and b["ball1"][3] <= b["right"][3]
        assert b["ball2"][1] == b["rooma"][0]  # on its room
        if not instruct:  # the vision variant: the carried ball hangs 2-4 rows above the room
            assert 2 <= b["roomb"][0] - b["ball1"][1] <= 4
    P = ImageEstimator(t, L).estimate_dict(render_state(t, L, s))
    assert {a for a, p in P.items() if p > 0.5} == {"at-robby(roomb)", "carry(ball1,right)", "free(left)", "at(ball2,rooma)"}


def test_stacks_stand_on_pegs_and_discs_and_clear_reads_both():
    t = task("hanoi", "p03")
    L = layout_for(t)
    assert L.regions == ("peg1", "peg2", "peg3") and L.items == ("d1", "d2", "d3")
    assert [L.size(d) for d in L.items] == [0, 1, 2]  # from the static `smaller`: d1 is the smallest
    s = _state(t, ["on(d1,d2)", "on(d2,peg3)", "on(d3,peg1)", "clear(d1)", "clear(d3)", "clear(peg2)"])
    b = _boxes(t, L, s)
    assert b["d2"][1] == b["peg3"][0] and b["d3"][1] == b["peg1"][0]  # on the pegs
    assert b["d1"][1] == b["d2"][0] and b["d2"][2] < b["d1"][2] and b["d1"][3] < b["d2"][3]  # d1 centred on the wider d2
    assert "steel" not in b  # no robot role: no robot
    P = ImageEstimator(t, L).estimate_dict(render_state(t, L, s))
    assert {a for a, p in P.items() if p > 0.5} == {"on(d1,d2)", "on(d2,peg3)", "on(d3,peg1)", "clear(d1)", "clear(d3)",
                                                     "clear(peg2)"}


def test_nesting_boxes_stand_on_the_floor_of_their_container_and_the_ground_is_drawn():
    t = task("containers", "p03")
    L = layout_for(t)
    assert L.containers == L.items == ("box1", "box2", "box3")
    s = _state(t, ["in(box1,box2)", "in(box2,box3)", "loose(box3)", "empty(box1)"])
    b = _boxes(t, L, s)
    assert b["box3"][1] == b["ground"][0]  # `base`: on the ground strip
    for inner, outer in (("box2", "box3"), ("box1", "box2")):
        assert b[inner][1] == b[outer][1] - FLOOR  # on the container's floor
        assert b[outer][2] + WALL < b[inner][2] and b[inner][3] < b[outer][3] - WALL  # between its walls
    P = ImageEstimator(t, L).estimate_dict(render_state(t, L, s))
    assert {a for a, p in P.items() if p > 0.5} == {"in(box1,box2)", "in(box2,box3)", "loose(box3)", "empty(box1)"}


def test_the_estimator_reads_pixels_not_states():
    """The same state drawn with a robot moved by hand reads the move: the atoms come from geometry."""
    t = task("gripper", "p01")
    L = layout_for(t)
    s = _state(t, ["at-robby(rooma)", "free(left)", "free(right)", "at(ball1,rooma)", "at(ball2,roomb)"])
    img = render_state(t, L, s)
    est = ImageEstimator(t, L)
    assert est.estimate_dict(img)["at-robby(rooma)"] > 0.99
    b = _boxes(t, L, s)
    y0, y1 = b["steel"][0], b["left"][1]
    dx = b["roomb"][2] - b["rooma"][2]
    moved = img.copy()
    moved[y0:y1, :] = img[y0, 0]  # the floor's colour where the robot was ...
    moved[y0:y1, b["steel"][2] + dx : b["steel"][3] + dx] = img[y0:y1, b["steel"][2] : b["steel"][3]]  # ... and it over roomb
    P = est.estimate_dict(moved)
    assert P["at-robby(roomb)"] > 0.99 and P["at-robby(rooma)"] < 0.01
    blank = np.full_like(img, img[0, 0])
    assert max(est.estimate_dict(blank)[f"at-robby({r})"] for r in L.regions) <= 0.5  # no robot seen: not at a room


def test_layout_kinds_come_from_atoms_that_can_hold():
    """Untyped IPC gripper: `at-robby(ball1)` is a feature, but no action adds it, so balls are no rooms."""
    t = ipc_gripper()
    L = layout_for(t, IPC_SPEC)
    assert L.regions == ("rooma", "roomb") and L.hands == ("left", "right")
    assert L.items == ("ball4", "ball3", "ball2", "ball1")
    P = ImageEstimator(t, L).estimate_dict(render_state(t, L, t.init_bits()))
    assert P["at-robby(ball1)"] < 1e-3 and P["at(rooma,rooma)"] < 1e-3 and P["at-robby(rooma)"] > 0.99


KITCHEN = """(define (domain kitchen) (:requirements :strips :typing) (:types thing hand shelf)
  (:predicates (at ?t - thing ?s - shelf) (holding ?t - thing) (free ?h - hand) (three ?t - thing ?h - hand ?s - shelf))
  (:action take :parameters (?t - thing ?s - shelf ?h - hand) :precondition (and (at ?t ?s) (free ?h))
    :effect (and (not (at ?t ?s)) (not (free ?h)) (holding ?t) (three ?t ?h ?s))))"""
KITCHEN_P = """(define (problem k) (:domain kitchen) (:objects cup - thing top - shelf h - hand)
  (:init (at cup top) (free h)) (:goal (holding cup)))"""


def test_spec_errors_name_the_role_and_predicate():
    t = task("gripper", "p01")
    cases = [
        ({"place": "at", "held": "carry", "empty": "free"}, "predicate\\(s\\) at-robby have no visual role"),
        ({**IPC_SPEC, "lid": "at"}, "unknown role 'lid'"),
        ({**IPC_SPEC, "agent": "at-robot"}, "role 'agent' names predicate 'at-robot', which domain gripper lacks"),
        ({**IPC_SPEC, "agent": "at"}, "role 'agent' needs a predicate of 1 arguments, 'at' has 2"),
        ({**IPC_SPEC, "held": "free"}, "predicate 'free' has two roles"),
        ({**IPC_SPEC, "empty": "at"}, "role 'empty' needs a predicate of 0 or 1 arguments, 'at' has 2"),
        ({**IPC_SPEC, "agent": 3}, "role 'agent' needs a predicate name"),
        ({**IPC_SPEC, "colours": {"ball1": [1, 2]}}, "the colour of 'ball1' must be \\[r, g, b\\]"),
        ({**IPC_SPEC, "colours": {"ball9": [1, 2, 3]}}, "'colours' names 'ball9'"),
        ({**IPC_SPEC, "smaller": "at"}, "'smaller' needs a static predicate, 'at' changes"),
    ]
    for spec, message in cases:
        with pytest.raises(InputError, match=message):
            layout_from_spec(t, spec)
    k = load_task(KITCHEN, KITCHEN_P)
    with pytest.raises(InputError, match="role 'held' needs a predicate of 1 or 2 arguments, 'three' has 3"):
        layout_from_spec(k, {"place": "at", "held": "three", "empty": "free"})
    with pytest.raises(InputError, match="role 'empty' names a gripper .* role 'held' needs a predicate of 2 arguments"):
        layout_from_spec(k, {"place": "at", "held": "holding", "empty": "free"})
    h = task("hanoi", "p03")
    with pytest.raises(InputError, match=r"cannot draw d1: it is on or in d2, which is never drawn \(a cycle"):
        render_state(h, layout_for(h), _state(h, ["on(d1,d2)", "on(d2,d1)"]))
    with pytest.raises(InputError, match="d1 on two items"):
        render_state(h, layout_for(h), _state(h, ["on(d1,d2)", "on(d1,peg1)"]))
    with pytest.raises(InputError, match="cannot draw ball1 in two places"):
        render_state(t, layout_for(t), _state(t, ["at-robby(rooma)", "at(ball1,rooma)", "carry(ball1,left)"]))
    with pytest.raises(InputError, match="cannot draw the robot at 2 regions"):
        render_state(t, layout_for(t), _state(t, ["at-robby(rooma)", "at-robby(roomb)"]))
    with pytest.raises(InputError, match="gripper left holding two items"):
        render_state(t, layout_for(t), _state(t, ["at-robby(rooma)", "carry(ball1,left)", "carry(ball2,left)"]))


def test_spec_files(tmp):
    t = ipc_gripper()
    good = tmp / "gripper.json"
    good.write_text(json.dumps(IPC_SPEC))
    assert read_spec(good) == IPC_SPEC
    assert layout_for(t, str(good)) == layout_for(t, good) == layout_for(t, IPC_SPEC)
    for text, message in [('{"place": ', "invalid layout spec JSON: Expecting value at line 1 column 11"),
                          ('["at"]', "a layout spec must be a JSON object"),
                          ('{"place": "at"}', "have no visual role"),
                          (b"\xff\xfe\x00", "cannot read layout spec")]:
        bad = tmp / "bad.json"
        bad.write_bytes(text if isinstance(text, bytes) else text.encode())
        with pytest.raises(InputError, match=f"^{bad}: .*{message}"):
            layout_for(t, bad)
    with pytest.raises(InputError, match="missing.json: layout spec not found"):
        read_spec(tmp / "missing.json")


@pytest.mark.vision
def test_ipc_gripper_renders_from_a_spec_file_through_the_cli_and_reads_back(tmp):
    """The done-when check: a problem nobody here wrote, a JSON spec, `fss-sat render --layout`."""
    from PIL import Image

    t = ipc_gripper()
    S = sample(t, 40)
    spec = tmp / "gripper.json"
    spec.write_text(json.dumps(IPC_SPEC, indent=2))
    states = tmp / "s.csv"
    write_states(t, S, states)
    out = tmp / "png"
    args = ["render", str(IPC / "domain.pddl"), str(IPC / "prob01.pddl"), "--states", str(states), "--layout", str(spec)]
    r = run_cli(*args, "-o", str(out))
    assert r.returncode == 0, r.stderr
    files = sorted(out.glob("*.png"))
    assert len(files) == len(S)
    images = [np.asarray(Image.open(f).convert("RGB")) for f in files]
    acc, per = read_right(t, layout_for(t, spec), S, images)
    assert acc >= 0.99 and min(per.values()) >= 0.99, per
    again = tmp / "png2"
    assert run_cli(*args, "-o", str(again)).returncode == 0
    assert [f.read_bytes() for f in files] == [f.read_bytes() for f in sorted(again.glob("*.png"))]
    walk_acc, _ = read_right(t, layout_for(t, spec), S, render_states(t, layout_for(t, spec), S, instruct=False, seed=3))
    assert walk_acc >= 0.99


@pytest.mark.vision
@pytest.mark.parametrize("domain,problem", SHIPPED)
def test_every_shipped_domain_renders_with_no_spec(domain, problem, tmp):
    t = task(domain, problem)
    states = tmp / "s.csv"
    write_states(t, sample(t, 3), states)
    r = run_cli("render", domain, problem, "--states", str(states), "-o", str(tmp / "png"))
    assert r.returncode == 0, r.stderr
    assert len(list((tmp / "png").glob("*.png"))) == 3


def test_bad_spec_files_exit_2_with_one_line(tmp):
    t = ipc_gripper()
    states = tmp / "s.csv"
    write_states(t, sample(t, 2), states)
    (tmp / "bad.json").write_text('{"agent": "at-robby",')
    (tmp / "wrong.json").write_text(json.dumps({**IPC_SPEC, "agent": "at"}))
    base = ["render", str(IPC / "domain.pddl"), str(IPC / "prob01.pddl"), "--states", str(states), "-o", str(tmp / "png")]
    for name, message in [("bad.json", "invalid layout spec JSON"), ("missing.json", "layout spec not found"),
                          ("wrong.json", "role 'agent' needs a predicate of 1 arguments, 'at' has 2")]:
        r = run_cli(*base, "--layout", str(tmp / name))
        assert r.returncode == 2, r.stderr
        assert r.stderr.startswith(f"error: {tmp / name}: ") and message in r.stderr, r.stderr
        assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr
    r = run_cli(*base)  # no spec, and no built-in layout for this domain: say how to give one
    assert r.returncode == 2 and "--layout SPEC.json" in r.stderr and r.stderr.count("\n") == 1
