"""The built pages load nothing from the network, and every page with math loads the bundled MathJax."""

import re

import pytest
from docs_site import page_resources

REMOTE = re.compile(r"^(https?:)?//", re.IGNORECASE)
CSS_REMOTE = re.compile(r"(@import\s+(url\()?|url\()\s*['\"]?(https?:)?//", re.IGNORECASE)


def pages(root):
    return sorted(root.rglob("*.html"))


def test_no_page_loads_a_remote_script_or_stylesheet(built_html):
    remote = {}
    for page in pages(built_html):
        found = page_resources(page)
        urls = [u for u in found.scripts + found.stylesheets if REMOTE.match(u)]
        urls += [f"<style>: {css.strip()[:120]}" for css in found.inline_styles
                 if CSS_REMOTE.search(css)]
        if urls:
            remote[str(page.relative_to(built_html))] = urls
    assert not remote, f"pages that load scripts or stylesheets over the network: {remote}"


def test_no_bundled_stylesheet_imports_from_the_network(built_html):
    remote = [str(css.relative_to(built_html)) for css in sorted(built_html.rglob("*.css"))
              if CSS_REMOTE.search(css.read_text(encoding="utf-8", errors="replace"))]
    assert not remote, f"stylesheets that import fonts or styles over the network: {remote}"


def test_every_page_with_math_loads_the_local_mathjax(built_html):
    math_pages = {}
    for page in pages(built_html):
        found = page_resources(page)
        if found.math_elements:
            math_pages[page] = found
    # The theory page is full of equations: if none is found, the check looks at nothing.
    assert built_html / "theory.html" in math_pages, "no math found in theory.html"
    without = {}
    for page, found in math_pages.items():
        local = [page.parent / src.split("?")[0] for src in found.scripts
                 if "mathjax" in src.lower() and not REMOTE.match(src)]
        if not any(p.resolve().is_file() and p.resolve().is_relative_to(
                (built_html / "_static" / "mathjax").resolve()) for p in local):
            without[str(page.relative_to(built_html))] = found.scripts
    assert not without, f"pages with math but no local _static/mathjax script: {without}"


@pytest.mark.parametrize("font", ["MathJax_Main-Regular.woff", "MathJax_Math-Italic.woff"])
def test_mathjax_fonts_are_bundled(built_html, font):
    fonts = built_html / "_static" / "mathjax" / "output" / "chtml" / "fonts" / "woff-v2"
    assert (fonts / font).is_file(), f"{font} missing from {fonts}"
