"""What each FMU carries to explain itself (FMI 2.0.4, section 2.3): ``documentation/index.html`` generated from the
model table, ``documentation/licenses/LICENSE.txt`` (the project's license) and ``model.png``, a small pictogram.

The page says what the FMU computes (the paper's equation numbers come with every parameter's description), lists
every variable with causality, type, unit, default, range and description, its communication-step rule, how to
connect it and a minimal FMPy example.  It is XHTML-clean (the tests parse it as XML).
"""

from __future__ import annotations

import html
import io
from importlib import metadata
from pathlib import Path

from .models import Model, interface

ROOT = Path(__file__).resolve().parent.parent
#: Pictogram size in pixels (FMPy's GUI shows it as the FMU's icon).
PICTOGRAM_PX = 128
_DPI = 64


def license_text() -> str:
    """The project's license: ``LICENSE`` of a source checkout, else the installed distribution's copy."""
    path = ROOT / "LICENSE"
    if path.is_file():
        return path.read_text()
    dist = metadata.distribution("mwmr-fmi")
    for name in ("licenses/LICENSE", "LICENSE"):
        text = dist.read_text(name)
        if text:
            return text
    raise FileNotFoundError("the project's LICENSE is neither in the checkout nor in the installed distribution")


#: Where the example set-up of a host without Python puts its Python environment (any folder the tool can read).
HOST_VENV = "/opt/mwmr-python"
#: The shared libpython of the example set-up: Debian 12's CPython 3.11 (the package ``libpython3.11``).
HOST_LIBPYTHON = "/usr/lib/x86_64-linux-gnu/libpython3.11.so.1.0"


def host_setup(requirements: list[str]) -> list[tuple[str, str]]:
    """The set-up of a host without Python (a C tool, OMSimulator, the FMU Compliance Checker, libcosim's C++
    tools) on another Linux x86-64 machine, as (what, shell command) steps for Debian 12: every FMU's page and the
    README show it, and ``tests/fmus/test_embedding.py`` follows it in a mount namespace that hides the building
    Python, every venv, the checkout and HOME."""
    quoted = " ".join(f"'{r}'" for r in requirements)
    return [
        ("a Python 3.10 to 3.13 with its shared libpython (Debian: python3, python3-venv and libpython3.11)",
         "apt-get install -y python3 python3-venv libpython3.11"),
        ("a venv with the FMUs' requirements (the lines of resources/requirements.txt)",
         f"python3 -m venv {HOST_VENV} && {HOST_VENV}/bin/pip install {quoted}"),
        ("in the tool's environment (a GUI launcher may not pass the shell's on: set them where it starts): the "
         "libpython, the venv's packages and a UTF-8 locale",
         f"export MWMR_FMU_LIBPYTHON={HOST_LIBPYTHON} PYTHONPATH={HOST_VENV}/lib/python3.11/site-packages "
         f"LANG=C.UTF-8"),
    ]


def _cell(text) -> str:
    return f"<td>{html.escape(str(text))}</td>"


def _example(model: Model) -> str:
    table = interface(model.name)
    outputs = [v.name for v in table.values() if v.causality == "output"][:3]
    return (f"from fmpy import simulate_fmu\n\n"
            f"result = simulate_fmu(\"{model.name}.fmu\", fmi_type=\"CoSimulation\", stop_time=1.0,\n"
            f"                      step_size={model.step_size!r}, output_interval={model.step_size!r})\n"
            f"print(result[{outputs!r}][-1])\n")


def index_html(model: Model, guid: str, version: str, requirements: list[str] = ()) -> str:
    """``documentation/index.html`` of ``model`` (``requirements``: the lines of its requirements.txt)."""
    setup = "\n".join(f"<li>{html.escape(what)}:<pre>{html.escape(cmd)}</pre></li>"
                      for what, cmd in host_setup(list(requirements)))
    table = interface(model.name)
    rows = []
    for v in table.values():
        p = v.parameter
        default = "" if p is None else p.default
        rows.append("<tr>" + "".join(_cell(x) for x in (v.name, v.causality, v.kind.capitalize(), v.unit, default,
                                                        "" if p is None else p.valid, v.description)) + "</tr>")
    counts = {c: sum(v.causality == c for v in table.values()) for c in ("parameter", "input", "output")}
    e = html.escape
    return f"""<!DOCTYPE html>
<html xmlns="http://www.w3.org/1999/xhtml" lang="en">
<head>
<meta charset="utf-8"/>
<title>{e(model.name)}: mwmr-fmi FMU</title>
<style>body {{ font-family: sans-serif; max-width: 70em; margin: 2em auto; }}
table {{ border-collapse: collapse; }} td, th {{ border: 1px solid #bbb; padding: 0.2em 0.5em; vertical-align: top; }}
th {{ background: #eee; }} code, pre {{ background: #f6f6f6; }}</style>
</head>
<body>
<h1>{e(model.name)}</h1>
<p><img src="../model.png" alt="{e(model.name)} pictogram" width="{PICTOGRAM_PX}" height="{PICTOGRAM_PX}"/></p>
<p>{e(model.description)}.</p>
<p>FMI 2.0 co-simulation FMU of <a href="https://doi.org/10.1007/s10489-021-02459-3">D. Wang et al., Applied
Intelligence 2021</a> (formation control of Mecanum-wheeled robots), built by mwmr-fmi {e(version)}, GUID
<code>{e(guid)}</code>. Equation numbers in brackets are the paper's; values marked "adopted" are the project's
reading where the paper is wrong, silent or ambiguous.</p>
<h2>Communication step</h2>
<p>Default step {model.step_size:g} s (DefaultExperiment); variable steps:
{"accepted" if model.variable_step else "not accepted (canHandleVariableCommunicationStepSize = false)"}.
A step the FMU cannot take within its own rule is refused with fmi2Discard and a message saying why.</p>
<h2>How to connect it</h2>
<p>{e(model.connect)}</p>
<h2>Variables ({counts["parameter"]} parameters, {counts["input"]} inputs, {counts["output"]} outputs)</h2>
<table>
<tr><th>name</th><th>causality</th><th>type</th><th>unit</th><th>default</th><th>allowed</th><th>description</th></tr>
{chr(10).join(rows)}
</table>
<p>Parameters are fixed: set them before or during initialisation mode; they are checked when it ends
(fmi2ExitInitializationMode fails with a message naming the variable, its value and its range).</p>
<h2>What a host needs</h2>
<p>A Python 3.10 to 3.13 with the packages of <code>resources/requirements.txt</code>
(<code>{e(" ".join(requirements))}</code>). A Python host (FMPy, libcosimpy, ecospy) runs the FMU in its own
interpreter: <code>pip install</code> them there. A host without Python on the machine that built the FMU needs no
set-up (the binary loads the libpython recorded in <code>resources/mwmr_python.txt</code>). On another machine
(Linux x86-64; the commands for Debian 12):</p>
<ol>
{setup}
</ol>
<p>The variables: <code>MWMR_FMU_LIBPYTHON</code> names the shared libpython to load (a host that has loaded one
already uses that one); <code>PYTHONPATH</code> the folder of the packages, when they are not in that Python's own
site-packages; <code>PYTHONHOME</code> that Python's prefix, only when its standard library is not at
<code>&lt;prefix&gt;/lib/python3.X</code> beside <code>&lt;prefix&gt;/lib/libpython3.X.so</code>. The interpreter the
FMU starts runs in UTF-8 mode without the user's site folder. When something is missing, fmi2Instantiate returns
NULL and its message names the FMU, the cause and what to install or set.</p>
<h2>A minimal FMPy example</h2>
<pre>{e(_example(model))}</pre>
<h2>License</h2>
<p>MIT: <a href="licenses/LICENSE.txt">licenses/LICENSE.txt</a>.</p>
</body>
</html>
"""


def pictogram_png(model: Model) -> bytes:
    """``model.png``: the robot (a body and four Mecanum wheels) with the model's role drawn on it."""
    import matplotlib

    matplotlib.use("Agg", force=False)
    from matplotlib.figure import Figure
    from matplotlib.patches import FancyBboxPatch, Rectangle

    size = PICTOGRAM_PX / _DPI
    fig = Figure(figsize=(size, size), dpi=_DPI)
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(0, 1)
    ax.set_ylim(0, 1)
    ax.axis("off")
    colour = {"MecanumLeader": "#2a6f97", "MecanumPlant": "#4d7c0f", "FormationMPC": "#9a3412",
              "WheelController": "#6b21a8"}.get(model.name, "#333333")
    ax.add_patch(FancyBboxPatch((0.25, 0.2), 0.5, 0.6, boxstyle="round,pad=0.02", fc=colour, ec="black"))
    for x, y in ((0.12, 0.62), (0.76, 0.62), (0.12, 0.18), (0.76, 0.18)):  # the four wheels
        ax.add_patch(Rectangle((x, y), 0.12, 0.2, fc="#222222", ec="black"))
        for k in range(3):  # the rollers at 45 degrees
            ax.plot([x + 0.01, x + 0.11], [y + 0.03 + 0.06 * k, y + 0.09 + 0.06 * k], color="#bbbbbb", lw=1)
    label = {"MecanumLeader": "L", "MecanumPlant": "P", "FormationMPC": "MPC", "WheelController": "SMC"}.get(
        model.name, model.name[:3])
    ax.text(0.5, 0.5, label, ha="center", va="center", color="white", fontsize=18 if len(label) < 3 else 13,
            fontweight="bold")
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=_DPI)
    return buf.getvalue()
