"""The HTML report of `satfmu analyze` in a real browser: headless Chromium loads analysis.html and
the test fails on a console message or script error, a resource that did not load, or an image that
did not decode (naturalWidth 0). (The paper's index is Markdown, index.md; its analysis report is
this same analysis.html.)

No Python dependency: Chromium runs as a subprocess (``--dump-dom``) on a copy of the page with a
small script injected first in its head; the script records console.error calls, uncaught errors
and failed resource loads as they happen and, at the load event, the images that did not decode,
into a <pre> element of the dumped DOM. Chromium's own console log (``--enable-logging=stderr``,
lines ``INFO:CONSOLE``) is read as well: the report has no scripts of its own, so any console
message there is a fault. Skips with a reason when Chromium is not installed (`.ci/run` installs the
Debian package ``chromium``).
"""
from __future__ import annotations

import json
import re
import shutil
import subprocess

import pytest

CHROMIUM = next((p for p in map(shutil.which, ("chromium", "chromium-browser", "google-chrome")) if p), None)
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="Chromium is not installed (Debian: apt-get install "
                                                          "chromium; .ci/run installs it)")

PROBE_ID = "satfmu-browser-check"
PROBE = """<script>
(function () {
  var found = {console: [], errors: [], resources: [], images: 0, broken: [], loaded: false};
  var error = console.error;
  console.error = function () {
    found.console.push(Array.prototype.map.call(arguments, String).join(" "));
    return error.apply(console, arguments);
  };
  window.addEventListener("error", function (e) {
    var t = e.target;
    if (t && t !== window && (t.src || t.href)) { found.resources.push((t.src || t.href).slice(0, 200)); }
    else { found.errors.push(String(e.message)); }
  }, true);
  window.addEventListener("unhandledrejection", function (e) { found.errors.push(String(e.reason)); });
  window.addEventListener("load", function () {
    var images = Array.prototype.slice.call(document.images);
    found.images = images.length;
    found.broken = images.filter(function (i) { return !i.complete || i.naturalWidth === 0; })
                         .map(function (i) { return i.alt || i.src.slice(0, 200); });
    found.loaded = true;
    var pre = document.createElement("pre");
    pre.id = "%s";
    pre.textContent = JSON.stringify(found);
    document.body.appendChild(pre);
  });
})();
</script>""" % PROBE_ID


def load_in_chromium(html_path, tmp_path) -> dict:
    """Load a copy of the page (probe injected) in headless Chromium; what the probe and the console saw."""
    text = html_path.read_text(encoding="utf-8")
    head = re.search(r"<head[^>]*>", text, re.IGNORECASE)
    assert head, f"{html_path}: no <head>"
    page = html_path.with_name(f".browser_check_{html_path.name}")     # beside it: relative links still resolve
    page.write_text(text[:head.end()] + PROBE + text[head.end():], encoding="utf-8")
    try:
        proc = subprocess.run([CHROMIUM, "--headless=new", "--disable-gpu", "--no-sandbox", "--enable-logging=stderr",
                               "--v=0", f"--user-data-dir={tmp_path / 'chromium-profile'}", "--no-first-run",
                               "--virtual-time-budget=5000", "--dump-dom", page.resolve().as_uri()],
                              capture_output=True, text=True, timeout=120)
    finally:
        page.unlink()
    assert proc.returncode == 0, f"chromium failed ({proc.returncode}): {proc.stderr[-2000:]}"
    probe = re.search(rf'<pre id="{PROBE_ID}">(.*?)</pre>', proc.stdout, re.DOTALL)
    assert probe, "the page did not finish loading within the browser's time budget"
    found = json.loads(probe.group(1).replace("&lt;", "<").replace("&gt;", ">").replace("&quot;", '"')
                       .replace("&amp;", "&"))
    found["console_log"] = [line for line in proc.stderr.splitlines() if ":CONSOLE" in line]
    return found


def faults(found: dict) -> list[str]:
    return ([f"console.error: {m}" for m in found["console"]] + [f"script error: {m}" for m in found["errors"]]
            + [f"resource did not load: {r}" for r in found["resources"]]
            + [f"image did not load: {i}" for i in found["broken"]]
            + [f"console: {line}" for line in found["console_log"]])


def test_the_check_finds_a_broken_page(tmp_path):
    page = tmp_path / "broken.html"
    page.write_text("<!DOCTYPE html><html><head><meta charset='utf-8'><link rel='stylesheet' href='gone.css'>"
                    "</head><body><img alt='missing figure' src='figures/missing.png'>"
                    "<img alt='bad data' src='data:image/png;base64,AAAA'>"
                    "<script>console.error('oops'); notDefined();</script></body></html>")
    found = load_in_chromium(page, tmp_path)
    assert found["broken"] == ["missing figure", "bad data"]
    assert any("gone.css" in r for r in found["resources"]) and any("missing.png" in r for r in found["resources"])
    assert found["console"] == ["oops"] and any("notDefined" in e for e in found["errors"])
    assert any("notDefined" in line for line in found["console_log"])


@pytest.fixture(scope="module")
def analysis_html(plant_fmus, tmp_path_factory):
    """`satfmu analyze` once (two mission times, to keep it short: the report's every section)."""
    from satfmu.cli import main

    out = tmp_path_factory.mktemp("analysis")
    assert main(["analyze", "--out", str(out), "--fmu-dir", str(plant_fmus[2].parent), "--mission-times", "0",
                 "30"]) == 0
    return out / "analysis.html"


def test_the_analysis_report_loads_cleanly(analysis_html, tmp_path):
    found = load_in_chromium(analysis_html, tmp_path)
    assert found["loaded"]
    assert not faults(found), "\n".join(faults(found))
    assert found["images"] == 7            # every figure of the report, each decoded
