"""Benchmark: the design page's update latency in a real browser (Debian's chromium driven by
Playwright): ``lspump app --params thesis-scenario2`` in a subprocess, the K_AG slider dragged
across the stability boundary like a user, the time from the mouse release until the rendered
verdict changed; against the server-side work of one update (``design.evaluate`` of the same
design) measured in the same run. Target: median < 0.5 s, max < 1.5 s. The page's behaviour is
tested by tests/app/test_app.py; the clock lives here.

    python benchmarks/bench_app.py            # 3 drags
    python benchmarks/bench_app.py --drags 9
"""

from __future__ import annotations

import argparse
import socket
import statistics
import subprocess
import sys
import time

CHROMIUM = "/usr/bin/chromium"
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking"]
_WAIT_CHANGED = """([cls, old]) => {
  function find(root) {
    for (const el of root.querySelectorAll('*')) {
      if (el.classList && el.classList.contains(cls)) return el;
      if (el.shadowRoot) { const f = find(el.shadowRoot); if (f) return f; }
    }
    return null;
  }
  const host = find(document);
  const div = host && host.shadowRoot && host.shadowRoot.querySelector('.bk-clearfix');
  return div && div.innerText !== old && div.innerText.length > 0;
}"""


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _text(page, cls: str) -> str:
    return page.locator(f".{cls} .bk-clearfix").inner_text()


def _drag(page, key: str, value: float, lo: float, hi: float) -> float:
    """Drag slider ``key`` to ``value``; the time [s] from the mouse release until the
    rendered verdict changed."""
    slider = page.locator(f".lspump-slider-{key}")
    track = slider.locator(".noUi-base").bounding_box()
    hb = slider.locator(".noUi-handle").bounding_box()
    y = hb["y"] + hb["height"] / 2
    page.mouse.move(hb["x"] + hb["width"] / 2, y)
    page.mouse.down()
    page.mouse.move(track["x"] + track["width"] * (value - lo) / (hi - lo), y, steps=10)
    old = _text(page, "lspump-verdict")
    t0 = time.perf_counter()
    page.mouse.up()
    page.wait_for_function(_WAIT_CHANGED, arg=["lspump-verdict", old], polling="raf", timeout=30000)
    return time.perf_counter() - t0


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--drags", type=int, default=3)
    n = ap.parse_args().drags
    from playwright.sync_api import sync_playwright

    from lspump.app import design

    knob = next(k for k in design.KNOBS if k.key == "K_AG")
    targets = [30.0 if i % 2 == 0 else 5.0 for i in range(n)]
    design.evaluate("thesis-scenario2", {"K_AG": 30.0})  # warm
    t0 = time.perf_counter()
    for v in targets:
        design.evaluate("thesis-scenario2", {"K_AG": v})
    t_eval = (time.perf_counter() - t0) / n
    port = _free_port()
    cmd = [sys.executable, "-c", "from lspump.cli import main; main()", "app"]
    cmd += ["--params", "thesis-scenario2", "--port", str(port)]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        for _ in range(300):
            try:
                with socket.create_connection(("127.0.0.1", port), timeout=0.5):
                    break
            except OSError:
                time.sleep(0.2)
        with sync_playwright() as pw:
            b = pw.chromium.launch(executable_path=CHROMIUM, args=ARGS, headless=True)
            page = b.new_page(viewport={"width": 1300, "height": 1050})
            page.goto(f"http://127.0.0.1:{port}/")
            page.locator(".lspump-verdict .bk-clearfix").wait_for(timeout=60000)
            lat = [_drag(page, "K_AG", v, knob.start, knob.end) for v in targets]
            b.close()
    finally:
        proc.terminate()
        proc.wait(timeout=10)
    med = statistics.median(lat)
    print(f"browser update latencies [s]: {[round(v, 3) for v in lat]}")
    print(f"server-side design.evaluate per update: {t_eval:.3f} s")
    print(
        f"median {med:.3f} s ({med / t_eval:.1f}x the server-side work), max {max(lat):.3f} s "
        f"(target median < 0.5 s, max < 1.5 s: "
        f"{'met' if med < 0.5 and max(lat) < 1.5 else 'MISSED'})"
    )


if __name__ == "__main__":
    main()
