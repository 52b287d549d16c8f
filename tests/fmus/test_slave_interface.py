"""The native layer's one slave interface: its C declaration (``fmus/csrc/mwmr_slave.h``) and its Python Protocol
(:class:`fmus.slave.Slave`) name the same operations and constants, the FMUs' slave satisfies it, and the glue owns
the lifecycle: a restored FMU state reports its own outputs whatever state the instance was in (initialisation
mode, after steps, after fmi2Reset), and a state the slave refuses leaves the instance as it was."""

from __future__ import annotations

import inspect
import json
import re
from pathlib import Path

import pytest

from fmus import FMU_NAMES
from fmus.adapter import BlockSlave
from fmus.slave import Phase, Slave, ValueType
from orchestration.loop.fmu import ComponentError

from .test_fmus import CASES, block_for, input_sequence
from ..helpers import EXCLUDED

CSRC = Path(__file__).resolve().parents[2] / "fmus" / "csrc"


def c_operations() -> list[str]:
    """The member names of ``mwmr_slave_ops`` that are operations (function pointers), in declaration order."""
    text = (CSRC / "mwmr_slave.h").read_text()
    body = re.search(r"typedef struct \{(.*?)\} mwmr_slave_ops;", text, re.S).group(1)
    body = re.sub(r"/\*.*?\*/", "", body, flags=re.S)
    return re.findall(r"\(\*(\w+)\)\s*\(", body)


def c_enum(name: str) -> dict[str, int]:
    text = (CSRC / "mwmr_slave.h").read_text() + (CSRC / "mwmr_model.h").read_text()
    found = (re.search(r"typedef enum\s*\{([^}]*)\}\s*" + name + r"\s*;", text) or
             re.search(r"enum " + name + r"\s*\{([^}]*)\}\s*;", text))
    body = found.group(1)
    body = re.sub(r"/\*.*?\*/", "", body, flags=re.S)
    out, value = {}, -1
    for item in filter(None, (i.strip() for i in body.split(","))):
        key, _, v = item.partition("=")
        value = int(v) if v.strip() else value + 1
        out[key.strip()] = value
    return out


def protocol_operations() -> list[str]:
    return [n for n, v in vars(Slave).items() if not n.startswith("_") and (callable(v) or isinstance(v, classmethod))]


def test_the_c_and_python_declarations_name_the_same_operations():
    ops = c_operations()
    assert len(ops) >= 12, ops  # the parse found the struct
    assert sorted(ops) == sorted(protocol_operations())


def test_phases_and_types_are_the_same_numbers_on_both_sides():
    assert {k.removeprefix("MWMR_PHASE_"): v for k, v in c_enum("mwmr_phase").items()} == \
        {p.name: p.value for p in Phase}
    assert {k.removeprefix("MWMR_"): v for k, v in c_enum("mwmr_type").items()} == \
        {t.name: t.value for t in ValueType}


def test_the_fmus_slave_satisfies_the_protocol():
    for name in protocol_operations():
        declared = inspect.signature(getattr(Slave, name))
        implemented = inspect.signature(getattr(BlockSlave, name))
        assert list(implemented.parameters) == list(declared.parameters), name


def test_the_slave_keeps_no_lifecycle_flags():
    """The glue owns the lifecycle: the adapter's source sets none of the flags it once had."""
    source = inspect.getsource(BlockSlave)
    assert not re.search(r"self\._(in_init|initialized|failed)\b", source)


def _outputs(inst, block):
    return inst.get([o for o in block.outputs if o not in EXCLUDED])


def _saved_after_steps(drive, fmu, name, n):
    params, h = CASES[fmu]
    block = block_for(fmu, params)
    seq = input_sequence(block, n + 10, seed=5)
    inst = drive(fmu, name, params)
    for k in range(n):
        inst.step(k * h, h, seq[k])
    return inst, block, seq, inst.c.get_state(), _outputs(inst, block)


def _continue(inst, block, seq, start, n):
    h = CASES[inst.c.archive.md.coSimulation.modelIdentifier][1]
    rows = []
    for k in range(start, start + n):
        inst.step(k * h, h, seq[k])
        rows.append(_outputs(inst, block))
    return rows


@pytest.mark.parametrize("fmu", FMU_NAMES)
def test_a_restored_state_reports_its_outputs_in_every_state(fmu, drive, archives):
    src, block, seq, saved, expected = _saved_after_steps(drive, fmu, "src", 20)
    blob = src.c.serialize_state(saved)
    reference = _continue(src, block, seq, 20, 5)
    for where in ("initialisation mode", "after steps", "after fmi2Reset", "instantiated"):
        inst = drive(fmu, f"dst-{where}", CASES[fmu][0])  # initialised, at t = 0
        if where == "initialisation mode":
            inst.c.reset()
            inst.c.setup(0.0)
            inst.c.enter_initialization()
        elif where == "after steps":
            _continue(inst, block, seq, 0, 7)
        elif where == "after fmi2Reset":
            _continue(inst, block, seq, 0, 3)
            inst.c.reset()
        else:
            inst.c.reset()
        for state in (saved, inst.c.deserialize_state(blob)):
            inst.c.set_state(state)
            assert _outputs(inst, block) == expected, where
            assert _continue(inst, block, seq, 20, 5) == reference, where


@pytest.mark.parametrize("fmu", FMU_NAMES)
def test_a_state_saved_in_initialisation_mode_previews_its_parameters_outputs(fmu, drive, archives):
    """The other way round: a state saved in initialisation mode, restored into an instance that has stepped, is in
    initialisation mode again, and its outputs are those of its own parameters' initial state."""
    params, h = CASES[fmu]
    block = block_for(fmu, params)
    inst = drive(fmu, "a", params)
    inst.c.reset()
    inst.c.setup(0.0)
    inst.c.enter_initialization()
    inst.c.set_parameters(params)
    in_init = inst.c.get_state()
    expected = block.initial_outputs(block.initial_state(), 0.0)
    inst.c.exit_initialization()
    _continue(inst, block, input_sequence(block, 10, seed=6), 0, 10)
    inst.c.set_state(in_init)
    got = _outputs(inst, block)
    assert got == {k: expected[k] for k in got}
    inst.c.exit_initialization()  # allowed again: the instance is in initialisation mode
    assert _outputs(inst, block) == {k: expected[k] for k in got}


#: Per FMU, a parameter and a value out of its range (the state then fails validation when restored).
OUT_OF_RANGE = {"MecanumLeader": ("omega_ref", -1.0), "MecanumPlant": ("m", -3.0), "FormationMPC": ("q", -1.0),
                "WheelController": ("eso_kz1", -20.0)}


def _edit_parameter(blob: bytes, name: str, value) -> bytes:
    """The serialized state with one parameter changed (the JSON of the slave after the layer's header)."""
    start = blob.index(b'{"version"')
    state = json.loads(blob[start:])
    assert name in state["values"]
    state["values"][name] = value
    edited = blob[:start] + json.dumps(state).encode()
    size_field = 16  # the header's total size (magic 8, format 4, header size 4)
    return edited[:size_field] + len(edited).to_bytes(8, "little") + edited[size_field + 8:]


@pytest.mark.parametrize("fmu", FMU_NAMES)
def test_a_refused_state_leaves_the_instance_as_it_was(fmu, drive):
    """A serialized state with a parameter edited out of range decodes, but restoring it is refused naming the
    cause, and the instance goes on exactly as if the call had not been made (not in the error state)."""
    src, block, seq, saved, _ = _saved_after_steps(drive, fmu, "src", 12)
    bad = _edit_parameter(src.c.serialize_state(saved), *OUT_OF_RANGE[fmu])
    inst, _, _, _, before = _saved_after_steps(drive, fmu, "dst", 12)
    decoded = inst.c.deserialize_state(bad)
    with pytest.raises(ComponentError) as err:
        inst.c.set_state(decoded)
    text = str(err.value)
    assert "refused" in text and "unchanged" in text and OUT_OF_RANGE[fmu][0] in text, text
    assert _outputs(inst, block) == before
    assert _continue(inst, block, seq, 12, 5) == _continue(src, block, seq, 12, 5)
