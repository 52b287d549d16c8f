"""The README's test command is the one CI runs."""

from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def test_ci_runs_the_readme_test_command():
    readme = (ROOT / "README.md").read_text()
    ci = (ROOT / ".ci" / "run").read_text().splitlines()
    command = [line for line in ci if line.startswith("python -m pytest")]
    assert len(command) == 1
    assert f"    {command[0]}\n" in readme


def test_the_from_python_script_runs_as_written(tmp_path, fmu_paths, monkeypatch):
    """The README's "From Python" script, every line of it, with a 2 s stop time instead of its 40 s (in a
    temporary folder, with the FMUs the tests built)."""
    import re

    readme = (ROOT / "README.md").read_text()
    code = re.search(r"## From Python\n.*?```python\n(.*?)```", readme, re.S).group(1)
    assert "stop_time=40.0" in code
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("MWMR_FMU_DIR", str(next(iter(fmu_paths.values())).parent))
    exec(compile(code.replace("stop_time=40.0", "stop_time=2.0"), "README.md", "exec"), {})
    figures = tmp_path / "out" / "heavier" / "figures"
    assert (figures / "formation.gif").is_file() and (figures / "trajectories.png").is_file()
