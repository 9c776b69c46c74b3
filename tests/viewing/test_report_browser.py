"""The pronk's report in a real browser: Debian's Chromium, headless, driven through Playwright (which uses that
executable and downloads no browser of its own). ``.ci/run`` installs Chromium; elsewhere the test is skipped
when it is missing, but in CI (``CI=true``) it must run."""

import os
import shutil

import pytest

CHROMIUM = shutil.which("chromium")
# as root in a container: no sandbox; the machine has no GPU and no network beyond its package registries
FLAGS = ["--no-sandbox", "--disable-gpu", "--no-first-run", "--disable-background-networking",
         "--disable-component-update", "--disable-sync", "--disable-quic"]


def test_the_pronk_report_opens_in_headless_chromium_with_no_errors_and_plays_its_video(pronk_report):
    if CHROMIUM is None:
        if os.environ.get("CI") == "true":
            pytest.fail("chromium is not on PATH in CI: .ci/run installs Debian's chromium package")
        pytest.skip("chromium is not on PATH (Debian: apt-get install chromium; .ci/run installs it)")
    from playwright.sync_api import sync_playwright

    problems = []
    with sync_playwright() as playwright:
        browser = playwright.chromium.launch(executable_path=CHROMIUM, args=FLAGS)
        try:
            page = browser.new_page()
            page.on("console", lambda m: problems.append(f"console {m.type}: {m.text}") if m.type == "error" else None)
            page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
            page.on("requestfailed", lambda r: problems.append(f"request failed: {r.url}"))
            page.goto(pronk_report.as_uri(), wait_until="load")
            page.wait_for_function("document.querySelector('video').readyState >= 1", timeout=20_000)
            video = page.evaluate("(v => [v.duration, v.videoWidth, v.videoHeight, !!v.error])"
                                  "(document.querySelector('video'))")
            images = page.evaluate("[...document.images].map(i => i.complete && i.naturalWidth > 0)")
        finally:
            browser.close()
    assert problems == []
    assert video == [pytest.approx(3.7, abs=0.05), 960, 540, False]
    assert images and all(images)
