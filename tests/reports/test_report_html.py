"""report.html: REPORT.md rendered by markdown-it-py, figures embedded, and what headless Chromium makes of it.

The Chromium check loads a copy of the page with a probe script that counts, once the page has loaded, the
tables, cells and headings the browser built and the images it decoded; the counts must be those of REPORT.md.
It needs Debian's ``chromium-headless-shell`` (or ``chromium``), which ``make test`` installs; without one it
is skipped.
"""

import base64
import html
import json
import re
import shutil
import subprocess
import zlib
from pathlib import Path

import pytest

from rankorder.reports import document as D

BROWSERS = ("chromium-headless-shell", "chromium", "chromium-browser", "google-chrome")
CHROMIUM = next((shutil.which(b) for b in BROWSERS if shutil.which(b)), None)
PROBE = """<script>addEventListener("load", () => {
  const images = [...document.images], probe = document.createElement("pre");
  probe.id = "probe";
  probe.textContent = JSON.stringify({
    tables: document.querySelectorAll("table").length,
    header_cells: document.querySelectorAll("th").length,
    cells: document.querySelectorAll("td").length,
    images: images.length,
    decoded: images.filter(i => i.complete && i.naturalWidth > 0).length,
    headings: [...document.querySelectorAll("h1, h2, h3")].map(h => h.textContent),
    code: document.querySelectorAll("code").length,
    scripts: document.scripts.length});
  document.body.append(probe);
});</script>"""


def png(width: int, height: int) -> bytes:
    """A grey PNG, written by hand (zlib only)."""
    def chunk(kind, data):
        return (len(data).to_bytes(4, "big") + kind + data
                + zlib.crc32(kind + data).to_bytes(4, "big"))
    rows = b"".join(b"\0" + b"\x80" * width for _ in range(height))
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", width.to_bytes(4, "big") + height.to_bytes(4, "big")
                                          + bytes([8, 0, 0, 0, 0]))
            + chunk(b"IDAT", zlib.compress(rows)) + chunk(b"IEND", b""))


BLOCKS = [D.h(1, "Run report: `traversal`"), D.p("A **bold** word, `code`, and <script>alert(1)</script> as text."),
          D.table(["population", "spikes"], [["`detect|0`", "1 234"], ["accumulator", "-"]]),
          D.img(f"{D.FIG_DIR}/raster.png", "raster of trial 0"), D.h(2, "Experiment"),
          D.md("| object | accuracy |\n|---|---|\n| A (S-C-E) | 100.0 % |\n\nsigma = 0.05, backend `numpy`.\n\n"
               "Agreement: 66.7 %.")]


def markdown_counts(text: str) -> dict:
    """What REPORT.md holds: tables, their header and body cells, images, headings (as text), code spans."""
    tables = header = cells = 0
    lines = text.splitlines()
    for i, line in enumerate(lines):
        if line.startswith("|---"):
            tables += 1
            header += len(re.split(r"(?<!\\)\|", lines[i - 1])) - 2
            j = i + 1
            while j < len(lines) and lines[j].startswith("|"):
                cells += len(re.split(r"(?<!\\)\|", lines[j])) - 2
                j += 1
    headings = [re.sub(r"^#+ ", "", h).replace("`", "") for h in lines if re.match(r"#{1,3} ", h)]
    return dict(tables=tables, header_cells=header, cells=cells, images=text.count("!["), headings=headings,
                code=len(re.findall(r"`[^`]+`", text)))


def in_chromium(page: Path, tmp: Path) -> dict:
    """Load ``page`` in headless Chromium with the probe, from a directory of its own (so that only what the page
    embeds can load); what the probe saw."""
    (tmp / "chromium").mkdir(exist_ok=True)
    probe = tmp / "chromium" / "probe.html"
    text = page.read_text(encoding="utf-8")
    assert text.count("</body>") == 1
    probe.write_text(text.replace("</body>", PROBE + "</body>"), encoding="utf-8")
    run = subprocess.run([CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--virtual-time-budget=10000",
                          "--dump-dom", probe.as_uri()], capture_output=True, text=True, timeout=120)
    found = re.search(r'<pre id="probe">(.*?)</pre>', run.stdout, re.S)
    assert found, f"no probe in Chromium's DOM (exit {run.returncode}): {run.stderr[-2000:]}"
    seen = json.loads(html.unescape(found.group(1)))
    seen["scripts"] -= 1  # the probe's own
    return seen


@pytest.fixture()
def written(tmp_path):
    (tmp_path / D.FIG_DIR).mkdir()
    (tmp_path / D.FIG_DIR / "raster.png").write_bytes(png(40, 30))
    return D.write(tmp_path, BLOCKS, "a report")


def test_html_is_the_markdown_rendered(written):
    md, page = written
    text = page.read_text()
    assert text.startswith("<!DOCTYPE html><html><head><meta charset='utf-8'><title>a report</title>")
    assert "<h1>Run report: <code>traversal</code></h1>" in text and "<h2>Experiment</h2>" in text
    assert "<strong>bold</strong>" in text and "&lt;script&gt;alert(1)&lt;/script&gt;" in text
    assert "<script>" not in text  # raw HTML is text
    assert "<td><code>detect|0</code></td>" in text  # the cell's escaped pipe is a pipe again
    assert "<td>A (S-C-E)</td>" in text and "<p>sigma = 0.05, backend <code>numpy</code>.</p>" in text
    data = base64.b64encode(png(40, 30)).decode("ascii")
    assert f'src="data:image/png;base64,{data}"' in text and 'alt="raster of trial 0"' in text
    assert text.count("<table>") == 2 and "figures/raster.png" not in text


@pytest.mark.skipif(CHROMIUM is None, reason="no headless Chromium (make test installs chromium-headless-shell)")
def test_chromium_builds_what_the_markdown_says(written, tmp_path):
    md, page = written
    seen = in_chromium(page, tmp_path)
    want = markdown_counts(md.read_text())
    assert want == dict(tables=2, header_cells=4, cells=6, images=1, code=4,
                        headings=["Run report: traversal", "Experiment"])
    assert seen == dict(want, decoded=1, scripts=0)


@pytest.mark.skipif(CHROMIUM is None, reason="no headless Chromium (make test installs chromium-headless-shell)")
def test_a_broken_figure_is_seen_by_chromium(tmp_path):
    """The probe is not vacuous: an image Chromium cannot decode is counted as not decoded."""
    (tmp_path / D.FIG_DIR).mkdir()
    (tmp_path / D.FIG_DIR / "raster.png").write_bytes(b"not a PNG at all")
    md, page = D.write(tmp_path, BLOCKS, "a report")
    seen = in_chromium(page, tmp_path)
    assert seen["images"] == 1 and seen["decoded"] == 0
