"""A corpus of damaged and wrong inputs to the commands that read files (``mwmr sweep --report``, ``mwmr run
--case``, ``mwmr plot``, system files and sweep specs): each ends with exit 2 (or 1 where the run itself failed)
and one line on stderr that names the input, never a traceback, and nothing is accepted that is wrong (an edited
case, a report row with an unknown status, a time column that does not increase).

The commands run in this process through ``orchestration.cli.main``: an exception that escaped it would fail the
test with its traceback.
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from orchestration.cli import main

#: The sweep of the corpus: two seeded cases of the paper scenario, 0.2 s each, in-process.
TINY_SPEC = """
[sweep]
name = "tiny"
base = "paper"
samples = 2
seed = 7
engine = "direct"
stop_time = 0.2
[vary]
controller = ["smc"]
mass_scale = { uniform = [0.9, 1.1] }
"""
#: Nesting of the deep files (Python's parsers recurse: a few thousand levels exhaust the stack).
DEEP = 5000


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    pytest.importorskip("dask.distributed")
    from orchestration.campaigns.sweep import load_spec, sweep
    from orchestration.loop.master import run
    from orchestration.results.files import write_run
    from orchestration.systems.scenarios import paper

    base = tmp_path_factory.mktemp("made")
    spec_file = base / "tiny.toml"
    spec_file.write_text(TINY_SPEC)
    res = sweep(load_spec(spec_file), base / "sweep", workers=1, progress=False)
    assert res["cases"] == 2 and res["ok_total"] == 2
    result = run(paper().with_overrides(stop_time=0.5), engine="direct", progress=False)
    write_run(result, base / "run", figures=False)
    return base


def _cli(argv, capsys) -> tuple[int, list[str]]:
    code = main([str(a) for a in argv])
    err = [line for line in capsys.readouterr().err.splitlines() if line.strip()]
    return code, err


def _copy(made: Path, what: str, tmp_path: Path) -> Path:
    return Path(shutil.copytree(made / what, tmp_path / what))


def _edit_json(path: Path, **changes) -> None:
    data = json.loads(path.read_text())
    data.update(changes)
    path.write_text(json.dumps(data))


def _first_case(folder: Path) -> Path:
    return sorted((folder / "cases").glob("*.json"))[0]


def _spec_json(text):
    def damage(folder):
        (folder / "spec.json").write_text(text)
    return damage


def _spec_field(**changes):
    def damage(folder):
        _edit_json(folder / "spec.json", **changes)
    return damage


def _case_text(data: bytes):
    def damage(folder):
        _first_case(folder).write_bytes(data)
    return damage


def _case_field(**changes):
    def damage(folder):
        _edit_json(_first_case(folder), **changes)
    return damage


def _replace_by_folder(name):
    def damage(folder):
        target = folder / name
        shutil.rmtree(target) if target.is_dir() else target.unlink()
        target.mkdir()
        (target / "keep").write_text("a user's file")
    return damage


def _replace_by_file(name):
    def damage(folder):
        target = folder / name
        shutil.rmtree(target) if target.is_dir() else target.unlink()
        target.write_text("a user's file")
    return damage


def _case_to_folder(folder):
    case = _first_case(folder)
    case.unlink()
    case.mkdir()


#: --report DIR on a damaged sweep folder: (damage, what the one line names).
REPORT_CASES = {
    "spec.json a list": (_spec_json("[]"), "spec.json"),
    "spec.json empty table": (_spec_json("{}"), "sweep.base"),
    "spec.json not JSON": (_spec_json("{"), "spec.json"),
    "spec.json deep": (_spec_json("[" * DEEP + "]" * DEEP), "nested too deeply"),
    "spec.json negative samples": (_spec_field(samples=-5), "sweep.samples"),
    "spec.json samples a string": (_spec_field(samples="x"), "sweep.samples"),
    "spec.json grid a list": (_spec_field(grid=[]), "grid"),
    "spec.json random a number": (_spec_field(random={"mass_scale": 3}), "vary.mass_scale"),
    "spec.json unknown requirement": (_spec_field(requirements={"heaviness": 1}), "requirements"),
    "spec.json base a number": (_spec_field(base=5), "sweep.base"),
    "spec.json unknown key": (_spec_field(colour="red"), "colour"),
    "spec.json case count a string": (_spec_field(cases="two"), "cases"),
    "case a list": (_case_text(b"[]"), "no case row"),
    "case an empty table": (_case_text(b"{}"), "its id"),
    "case not UTF-8": (_case_text(b"\xff\xfe{"), "not a text file"),
    "case truncated": (_case_text(b'{"id": "000'), "not valid JSON"),
    "case a folder": (_case_to_folder, "a folder"),
    "case controller pid": (_case_field(controller="pid"), "its controller is 'pid'"),
    "case status exploded": (_case_field(status="exploded"), "its status 'exploded'"),
    "case metric a string": (_case_field(IAVE_w1="big"), "its IAVE_w1"),
    "case sample a string": (_case_field(sample="zero"), "its sample"),
    "case value edited": (_case_field(mass_scale=1.0), "its mass_scale"),
    "case success a number": (_case_field(success=3), "its success"),
    "report.md a folder": (_replace_by_folder("report.md"), "report.md"),
    "figures a file": (_replace_by_file("figures"), "figures"),
}


@pytest.mark.parametrize("case", list(REPORT_CASES))
def test_a_damaged_sweep_folder_gets_one_line_from_report(made, tmp_path, capsys, case):
    damage, named = REPORT_CASES[case]
    folder = _copy(made, "sweep", tmp_path)
    damage(folder)
    code, err = _cli(["sweep", "--report", folder], capsys)
    assert code == 2 and len(err) == 1, err
    assert named in err[0] and "Traceback" not in err[0], err


def test_the_report_of_a_sound_folder_is_made_again(made, tmp_path, capsys):
    """(the corpus' reference: the same folder undamaged gives its report, exit 0)"""
    folder = _copy(made, "sweep", tmp_path)
    code, err = _cli(["sweep", "--report", folder], capsys)
    assert code == 0 and err == []


def _another_sweep(folder):
    """The first case of a sweep with another seed, copied into this one under its own name."""
    from orchestration.campaigns.sweep import expand, folder_spec

    spec = folder_spec(folder)
    other = next(expand(spec.__class__(**{**spec.__dict__, "seed": spec.seed + 1})))
    row = json.loads(_first_case(folder).read_text())
    row.update(other)
    (folder / "cases" / f"{other['id']}.json").write_text(json.dumps(row))
    return folder / "cases" / f"{other['id']}.json"


def _edited(**changes):
    def damage(folder):
        path = _first_case(folder)
        _edit_json(path, **changes)
        return path
    return damage


def _renamed(folder):
    path = _first_case(folder)
    new = path.with_name("00000-00000000.json")
    row = json.loads(path.read_text())
    row["id"] = new.stem
    new.write_text(json.dumps(row))
    return new


def _without_spec(folder):
    (folder / "spec.json").unlink()
    return _first_case(folder)


#: --case FILE with a case that is not its folder's: (damage returning the case file, what the line names).
REPLAY_CASES = {
    "a quantity heavy": (_edited(mass_scale="heavy"), "its mass_scale is 'heavy'"),
    "an edited id": (_edited(id="00000-deadbeef"), "its id"),
    "a string sample": (_edited(sample="0"), "its sample"),
    "a changed quantity": (_edited(mass_scale=1.05), "its mass_scale is 1.05"),
    "a case of another sweep": (_another_sweep, "none of the 2 cases"),
    "a renamed case": (_renamed, "none of the 2 cases"),
    "no spec.json beside": (_without_spec, "spec.json"),
}


@pytest.mark.parametrize("case", list(REPLAY_CASES))
def test_a_case_that_is_not_its_folders_is_refused_by_replay(made, tmp_path, capsys, case):
    damage, named = REPLAY_CASES[case]
    folder = _copy(made, "sweep", tmp_path)
    path = damage(folder)
    code, err = _cli(["run", "--case", path, "--out", tmp_path / "replay", "--quiet", "--no-figures"], capsys)
    assert code == 2 and len(err) == 1, err
    assert named in err[0], err
    assert not (tmp_path / "replay").exists()  # nothing ran


def test_a_sound_case_replays_equal(made, tmp_path, capsys):
    folder = _copy(made, "sweep", tmp_path)
    code, err = _cli(["run", "--case", _first_case(folder), "--out", tmp_path / "replay", "--quiet",
                      "--no-figures"], capsys)
    assert code == 0 and err == []


def _drop_column(name):
    def damage(folder):
        lines = (folder / "results.csv").read_text().splitlines()
        i = lines[0].split(",").index(name)
        (folder / "results.csv").write_text("\n".join(",".join(v for j, v in enumerate(line.split(",")) if j != i)
                                                      for line in lines) + "\n")
    return damage


def _rows(transform):
    def damage(folder):
        lines = (folder / "results.csv").read_text().splitlines()
        (folder / "results.csv").write_text("\n".join([lines[0], *transform(lines[1:])]) + "\n")
    return damage


def _results_text(text):
    def damage(folder):
        (folder / "results.csv").write_text(text)
    return damage


def _garbage_value(folder):
    lines = (folder / "results.csv").read_text().splitlines()
    fields = lines[3].split(",")
    fields[2] = "zz"
    lines[3] = ",".join(fields)
    (folder / "results.csv").write_text("\n".join(lines) + "\n")


def _header_only(folder):
    (folder / "results.csv").write_text((folder / "results.csv").read_text().splitlines()[0] + "\n")


def _figure_path_a_folder(folder):
    from orchestration.results.figures import RUN_FIGURES

    (folder / "figures").mkdir()
    (folder / "figures" / f"{next(iter(RUN_FIGURES))}.png").mkdir()


#: mwmr plot on a damaged run folder or with an unusable --out: (damage, extra arguments, what the line names).
PLOT_CASES = {
    "a missing column": (_drop_column("plant1.x"), (), "no column 'plant1.x'"),
    "no time column": (_drop_column("time"), (), "not time"),
    "reversed time": (_rows(lambda rows: rows[::-1]), ("--animate",), "time does not increase"),
    "constant time": (_rows(lambda rows: [",".join(["0", *r.split(",")[1:]]) for r in rows]), ("--animate",),
                      "time does not increase"),
    "an empty results.csv": (_results_text(""), (), "empty"),
    "a header and no rows": (_header_only, (), "no rows"),
    "a value that is not a number": (_garbage_value, (), "'zz'"),
    "a short row": (_rows(lambda rows: [*rows[:-1], rows[-1].rsplit(",", 3)[0]]), (), "results.csv"),
    "results.csv a folder": (_replace_by_folder("results.csv"), (), "a folder"),
    "results.csv missing": (lambda f: (f / "results.csv").unlink(), (), "no such results file"),
    "run.json a list": (lambda f: (f / "run.json").write_text("[]"), (), "run.json"),
    "run.json without system": (lambda f: _edit_json(f / "run.json", system={"name": "x"}), (), "run.json"),
    "run.json deep": (lambda f: (f / "run.json").write_text("{\"a\": " + "[" * DEEP + "]" * DEEP + "}"), (),
                      "nested too deeply"),
    "--out a file": (lambda f: (f / "note.txt").write_text("x"), ("--out", "{run}/note.txt"), "note.txt"),
    "--out below a file": (lambda f: (f / "note.txt").write_text("x"), ("--out", "{run}/note.txt/figs"),
                           "note.txt"),
    "--out under /proc": (lambda f: None, ("--out", "/proc/mwmr-figures"), "/proc/mwmr-figures"),
    "a figure's name taken by a folder": (_figure_path_a_folder, (), "figures"),
}


@pytest.mark.parametrize("case", list(PLOT_CASES))
def test_plot_of_a_damaged_run_folder_gets_one_line(made, tmp_path, capsys, case):
    damage, extra, named = PLOT_CASES[case]
    folder = _copy(made, "run", tmp_path)
    damage(folder)
    code, err = _cli(["plot", folder, *(a.format(run=folder) for a in extra)], capsys)
    assert code == 2 and len(err) == 1, err
    assert named in err[0], err


def _system_file(tmp_path: Path, connections: list[str], name: str | None = None) -> Path:
    """A one-plant system file: its wheel torques constant, or fed as ``connections`` say."""
    fed = {c.split("->")[1].strip().split(".")[1] for c in connections}
    inputs = ", ".join(f"{t} = 0.0" for t in ("tau1", "tau2", "tau3", "tau4") if t not in fed)
    head = f'name = "{name}"\n' if name else ""
    path = tmp_path / "one-plant.toml"
    path.write_text(f"connections = {json.dumps(connections)}\n\n[system]\n{head}stop_time = 0.1\n\n"
                    f"[[components]]\nname = \"plant1\"\nfmu = \"MecanumPlant\"\ninputs = {{ {inputs} }}\n")
    return path


#: Inputs of `mwmr run` and `mwmr sweep` that are files: (writer, command, what the line names).
FILE_CASES = {
    "a system feeding an input from its own output": (
        lambda p: _system_file(p, ["plant1.tau_sat1 -> plant1.tau1"]), "run", "own output"),
    "a system named by a path": (lambda p: _system_file(p, [], name="../../x"), "run", "system.name"),
    "a system file nested deep": (lambda p: _write(p / "deep.toml", "a = " + "[" * DEEP + "]" * DEEP), "run",
                                  "nested too deeply"),
    "a system file not UTF-8": (lambda p: _write(p / "latin.toml", b"name = \"\xe9\"\n"), "run", "not a text file"),
    "a sweep spec nested deep": (lambda p: _write(p / "deep.toml", "a = " + "[" * DEEP + "]" * DEEP), "sweep",
                                 "nested too deeply"),
    "a sweep spec with [sweep] a number": (lambda p: _write(p / "spec.toml", "sweep = 3\n"), "sweep", "sweep"),
    "a sweep spec with [vary] a list": (lambda p: _write(p / "spec.toml", "vary = [1]\n[sweep]\nbase = \"paper\"\n"),
                                        "sweep", "vary"),
    "a sweep spec a folder": (lambda p: (p / "spec.toml").mkdir() or p / "spec.toml", "sweep", "a folder"),
}


def _write(path: Path, content) -> Path:
    path.write_bytes(content if isinstance(content, bytes) else content.encode())
    return path


@pytest.mark.parametrize("case", list(FILE_CASES))
def test_a_bad_system_file_or_spec_gets_one_line(tmp_path, capsys, case, monkeypatch):
    write, command, named = FILE_CASES[case]
    monkeypatch.chdir(tmp_path)
    path = write(tmp_path)
    argv = ["run", path, "--engine", "direct", "--quiet", "--no-figures"] if command == "run" else \
        ["sweep", path, "--quiet"]
    code, err = _cli(argv, capsys)
    assert code == 2 and len(err) == 1, err
    assert named in err[0], err
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").iterdir())


def test_the_one_plant_system_of_the_corpus_runs(tmp_path, capsys, monkeypatch):
    """(the reference of the system cases: without the damage the same file runs)"""
    monkeypatch.chdir(tmp_path)
    code, err = _cli(["run", _system_file(tmp_path, []), "--engine", "direct", "--quiet", "--no-figures"], capsys)
    assert code == 0, err


def test_a_wheel_controller_fed_by_its_plant_runs_and_is_reported(tmp_path, capsys, monkeypatch):
    """A system the chain finder once misread: a wheel controller whose w_d comes from its plant (no MPC) was taken
    for a follower with the plant as its MPC, and the run failed at once ("KeyError: 'plant1.w_d1'"). Now it runs,
    and the summary says the follower has no MPC; its speed errors are 0 (w_d is w)."""
    monkeypatch.chdir(tmp_path)
    wheels = range(1, 5)
    connections = ([f"ctrl1.tau{w} -> plant1.tau{w}" for w in wheels] + [f"plant1.w{w} -> ctrl1.w{w}" for w in wheels]
                   + [f"plant1.w{w} -> ctrl1.w_d{w}" for w in wheels])
    inputs = ", ".join(f"w_d_dot{w} = 0.0" for w in wheels)
    path = tmp_path / "no-mpc.toml"
    path.write_text(f"connections = {json.dumps(connections)}\n\n[system]\nstop_time = 0.2\n\n[[components]]\n"
                    f"name = \"plant1\"\nfmu = \"MecanumPlant\"\n\n[[components]]\nname = \"ctrl1\"\n"
                    f"fmu = \"WheelController\"\ninputs = {{ {inputs} }}\n")
    code = main(["run", str(path), "--engine", "direct", "--quiet", "--no-figures"])
    out = capsys.readouterr().out
    assert code == 0 and "follower 1 (no MPC, ctrl1, plant1; eso-asmc)" in out
    metrics = json.loads((tmp_path / "out" / "no-mpc" / "metrics.json").read_text())
    assert metrics["followers"][0]["table3"]["IAVE"] == [0.0, 0.0, 0.0, 0.0]


def test_a_resume_with_a_smaller_limit_keeps_the_other_cases_for_the_report(made, tmp_path, capsys):
    """A sweep run again into its folder with --limit 1 checks its one case and says nothing of the other's file,
    which it does not run; spec.json then counts 1 case, and --report still takes both (a case's number is in its
    id): the checks refuse what is wrong, not what an earlier, larger run left."""
    from orchestration.campaigns.sweep import load_spec

    folder = _copy(made, "sweep", tmp_path)
    (tmp_path / "tiny.toml").write_text(TINY_SPEC)
    code, err = _cli(["sweep", tmp_path / "tiny.toml", "--out", folder, "--limit", "1", "--workers", "1", "--quiet"],
                     capsys)
    assert code == 0 and err == [], err
    assert json.loads((folder / "spec.json").read_text())["cases"] == 1
    assert load_spec(tmp_path / "tiny.toml").samples == 2
    code, err = _cli(["sweep", "--report", folder], capsys)
    assert code == 0 and err == []
    assert len((folder / "summary.csv").read_text().splitlines()) == 1 + 2  # (the header, both cases)


def test_a_run_into_a_folder_holding_a_deeply_nested_run_json_is_refused_in_one_line(tmp_path, capsys):
    """The output folder's run.json is read to tell an earlier run's files from a user's: nested too deeply to be
    read, it is no earlier run's, and the run is refused naming it (no RecursionError)."""
    out = tmp_path / "out"
    out.mkdir()
    (out / "run.json").write_text("{\"files\": " + "[" * DEEP + "]" * DEEP + "}")
    code, err = _cli(["run", "paper", "--engine", "direct", "--stop-time", "0.1", "--quiet", "--no-figures",
                      "--out", out], capsys)
    assert code == 2 and len(err) == 1 and "run.json" in err[0], err
