"""The offline HTML site (``python -m plancomm book --html``): it builds from the committed
notebooks, and every chapter renders with its figures in headless Chromium."""

from __future__ import annotations

import functools
import http.server
import shutil
import subprocess
import threading

import nbformat
import pytest

from plancomm.book import build_html, chapter_title, chapters

pytestmark = pytest.mark.slow  # the HTML site build
pytest.importorskip(
    "jupyter_book", reason="the site builder is the [site] extra: pip install -e '.[site]'"
)
pytest.importorskip(
    "mathjax", reason="MathJax's files are the [site] extra: pip install -e '.[site]'"
)

CHROMIUM = shutil.which("chromium") or shutil.which("chromium-browser")


def _figures(notebook) -> int:
    """Image outputs of a notebook (what its page must show)."""
    return sum(
        1
        for c in notebook.cells
        for o in c.get("outputs", [])
        if any(k.startswith("image/") for k in o.get("data", {}))
    )


@pytest.fixture(scope="module")
def site(tmp_path_factory):
    return build_html(tmp_path_factory.mktemp("site"))


def test_the_site_has_every_chapter_with_its_figures(site):
    index = (site / "intro.html").read_text()
    for source in chapters():
        notebook = nbformat.read(source.with_suffix(".ipynb"), as_version=4)
        page = (site / f"{source.stem}.html").read_text()
        assert f"{source.stem}.html" in index  # the roadmap links it
        assert page.count("<img") >= _figures(notebook), source.stem
    # formulas are typeset by the site's own MathJax, not one fetched from a CDN
    assert (site / "_static" / "mathjax" / "tex-mml-chtml.js").is_file()
    a2c = (site / "02_a2c.html").read_text()
    assert "_static/mathjax/tex-mml-chtml.js" in a2c and "cdn.jsdelivr.net" not in a2c
    assert a2c.count("_static/mathjax/") == 1  # the entry script alone: it loads the rest
    episode = (site / "01_environment.html").read_text()
    assert "data:image/gif;base64" in episode  # the episode plays as an embedded GIF ...
    assert "new Animation(" not in episode  # ... not as a JavaScript player


@pytest.mark.skipif(CHROMIUM is None, reason="Chromium is absent: the browser check is skipped")
def test_every_chapter_renders_in_headless_chromium(site, tmp_path):
    handler = functools.partial(http.server.SimpleHTTPRequestHandler, directory=str(site))
    server = http.server.ThreadingHTTPServer(("127.0.0.1", 0), handler)
    threading.Thread(target=server.serve_forever, daemon=True).start()
    flags = [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-quic",
        "--no-first-run",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        f"--user-data-dir={tmp_path / 'profile'}",
        "--window-size=1280,2400",
        "--virtual-time-budget=5000",
    ]
    try:
        for source in chapters():
            notebook = nbformat.read(source.with_suffix(".ipynb"), as_version=4)
            url = f"http://127.0.0.1:{server.server_address[1]}/{source.stem}.html"
            dom = subprocess.run(
                [CHROMIUM, *flags, "--dump-dom", url], capture_output=True, text=True, timeout=120
            ).stdout
            assert chapter_title(notebook).split(".")[0] in dom, source.stem
            assert dom.count("<img") >= _figures(notebook), source.stem
            if "$" in source.read_text():  # a chapter with formulas: typeset, offline
                assert "<mjx-container" in dom, source.stem
            shot = tmp_path / f"{source.stem}.png"
            subprocess.run(
                [CHROMIUM, *flags, f"--screenshot={shot}", url],
                capture_output=True,
                timeout=120,
                check=True,
            )
            assert shot.stat().st_size > 20_000, source.stem  # a page, not a blank
    finally:
        server.shutdown()
