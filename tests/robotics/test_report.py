"""The HTML report of a study: sections, embedded figures, and rendering in a real browser."""

from __future__ import annotations

import base64
import json
import re
import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest

pytest.importorskip("matplotlib")

from robotics.experiments.report import markdown_to_html, write_report
from robotics.experiments.sweep import run_sweep

pytestmark = pytest.mark.robotics

SWEEP = """[sweep]
name = "tiny"
description = "Two reward factors & a preset, <tiny> runs."
seeds = 2
steps = 40

[[runs]]
name = "s1_height"
preset = "s1_height"
set = { test_episode_steps = 20 }

[[grids]]
name = "reward_factor"
preset = "s1_height"
set = { test_episode_steps = 20, episode_steps = 15 }
vary = { reward_factor = [0.005, 0.02] }
"""
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def study(tmp_path_factory) -> Path:
    """A finished tiny sweep (3 configurations × 2 seeds) and its report."""
    root = tmp_path_factory.mktemp("study")
    (root / "tiny.toml").write_text(SWEEP)
    results = run_sweep(root / "tiny.toml", root / "out", jobs=2, echo=lambda _: None)
    assert {r.status for r in results} == {"done"}
    write_report(root / "out")
    return root / "out"


def _images(page: str) -> list[bytes]:
    sources = re.findall(r'<img [^>]*src="([^"]*)"', page)
    assert all(s.startswith("data:image/png;base64,") for s in sources)
    return [base64.b64decode(s.split(",", 1)[1], validate=True) for s in sources]


def test_report_is_one_well_formed_page_with_every_figure_embedded(study: Path) -> None:
    page = (study / "report.html").read_text(encoding="utf-8")
    ET.fromstring(page.split("\n", 1)[1])  # well-formed (XHTML syntax): raises otherwise
    assert "src=\"http" not in page and "<script" not in page and "<link" not in page
    images = _images(page)
    # learning curves (2), weights of 3 configurations, one sensitivity figure
    assert len(images) == 6 and all(png.startswith(PNG) and len(png) > 5_000
                                    for png in images)
    headings = re.findall(r"<h2>(.*?)</h2>", page)
    assert headings == ["Runs", "Results", "Learning curves", "Weights of the median run",
                        "Sensitivity"]
    assert "Two reward factors &amp; a preset, &lt;tiny&gt; runs." in page
    assert "3 configurations, 6 finished runs" in page
    # the preset-named configuration was changed (its test laps): no thesis numbers beside
    assert "<td>s1_height (changed)</td><td>2</td>" in page
    assert "<td>reward_factor-0.005</td><td>2</td>" in page
    assert "<h3>reward_factor</h3>" in page


def test_report_names_the_median_run_and_lists_unfinished_and_failed_jobs(
        study: Path, tmp_path: Path) -> None:
    copy = tmp_path / "out"
    shutil.copytree(study, copy)
    errors = {s: json.loads((copy / "reward_factor-0.02" / f"seed{s}" / "metrics.json")
                            .read_text())["test"]["mean_abs_error_m"] for s in (0, 1)}
    median_seed = min(errors, key=lambda s: (errors[s], s))  # the lower middle of two
    page = write_report(copy).read_text()
    assert f"reward_factor-0.02: seed {median_seed}, test e =" in page
    metrics = copy / "reward_factor-0.005" / "seed1" / "metrics.json"
    data = json.loads(metrics.read_text())
    del data["test"]
    metrics.write_text(json.dumps(data))
    status = json.loads((copy / "sweep.json").read_text())
    status["jobs"][0].update(status="failed", attempts=2)
    (copy / "sweep.json").write_text(json.dumps(status))
    page = write_report(copy, tmp_path / "r.html").read_text()
    assert "Not finished (no test yet): reward_factor-0.005 seed 1." in page
    assert f"{status['jobs'][0]['name']} seed {status['jobs'][0]['seed']}: failed after 2" in page
    with pytest.raises(FileNotFoundError, match="holds no run folder"):
        write_report(tmp_path / "empty")


def test_markdown_tables_and_paragraphs_become_escaped_html() -> None:
    text = "# Title\n\n| a | b<c |\n|---|---|\n| 1 | x & y |\n\nSome\ntext."
    assert markdown_to_html(text) == (
        "<h2>Title</h2>\n<table><thead><tr><th>a</th><th>b&lt;c</th></tr></thead><tbody>"
        "<tr><td>1</td><td>x &amp; y</td></tr></tbody></table>\n<p>Some text.</p>")


def test_report_renders_in_a_headless_browser(study: Path, tmp_path: Path) -> None:
    browser = next((shutil.which(n) for n in ("chromium", "chromium-browser", "google-chrome")
                    if shutil.which(n)), None)
    if browser is None:
        pytest.skip("no Chromium installed (Debian: apt install chromium); the report's HTML "
                    "is still checked by the other tests")
    # a copy whose script, after the page has loaded, records which images were decoded
    page = (study / "report.html").read_text(encoding="utf-8").replace(
        "</body>", "<script>addEventListener('load', () => document.body.setAttribute("
        "'data-decoded', Array.from(document.images).map(i => i.complete && "
        "i.naturalWidth > 0 ? 1 : 0).join('')));</script></body>")
    probe = tmp_path / "probe.html"
    probe.write_text(page, encoding="utf-8")
    flags = ["--headless", "--no-sandbox", "--disable-gpu", "--hide-scrollbars"]
    dom = subprocess.run([browser, *flags, "--virtual-time-budget=5000", "--dump-dom",
                          probe.as_uri()], capture_output=True, text=True, timeout=120,
                         check=True).stdout
    assert 'data-decoded="111111"' in dom
    shot = tmp_path / "shot.png"
    subprocess.run([browser, *flags, "--window-size=1200,3000", f"--screenshot={shot}",
                    (study / "report.html").as_uri()], capture_output=True, timeout=120,
                   check=True)
    from PIL import Image

    with Image.open(shot) as image:
        colours = image.convert("RGB").getcolors(maxcolors=1 << 20)
    assert image.size == (1200, 3000) and colours is not None and len(colours) > 50


def test_report_compares_dqn_runs_with_their_cost(tmp_path: Path) -> None:
    pytest.importorskip("torch")
    pytest.importorskip("stable_baselines3")
    from robotics.experiments.sweep import RunSpec, run_specs

    spec = RunSpec(name="dqn_thesis", controller="dqn", preset="thesis", steps=160,
                   values={"checkpoint_every": 80, "learning_starts": 40, "buffer_size": 200,
                           "test_episode_steps": 20})
    [result] = run_specs(tmp_path, [spec], [0], jobs=1, echo=lambda _: None)
    assert result.status == "done", (tmp_path / "logs" / "dqn_thesis.seed0.log").read_text()
    page = write_report(tmp_path).read_text()
    headings = re.findall(r"<h2>(.*?)</h2>", page)
    assert headings == ["Runs", "Learning curves", "R-STDP against DQN"]
    assert "<td>DQN, thesis preset</td><td>1</td>" in page
    assert "143,000 multiply-accumulates" in page
    assert len(_images(page)) == 3  # two learning-curve figures and the comparison's
